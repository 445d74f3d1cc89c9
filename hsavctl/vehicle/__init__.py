"""The winged-cone longitudinal model: parameters, equations of motion and trim."""
