"""Output writers and readers: the run folder (:mod:`~hsavctl.io.run_folder` writes it,
:mod:`~hsavctl.io.run_folder_read` reads it), atomic files,
self-describing Parquet time series, Rerun recordings.

Heavy libraries (pyarrow, rerun) are imported by the submodules, not here, so that importing
``hsavctl.io`` stays cheap.
"""
