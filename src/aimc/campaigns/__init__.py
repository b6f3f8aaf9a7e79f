"""Landing campaigns: a grid of cells (controller × mean wind × turbulence × fault) flown
thousands to millions of times, the results stored as Parquet, and their report."""
