"""Output writers and readers: atomic files, self-describing Parquet time series, Rerun recordings.

Heavy libraries (pyarrow, rerun) are imported by the submodules, not here, so that importing
``hsavctl.io`` stays cheap.
"""
