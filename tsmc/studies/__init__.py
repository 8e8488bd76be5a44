"""Studies: grids of gains and options, random draws, executors, the Parquet store."""
