//! Sweep results: CSV and Parquet writers and readers, shard merging and resumption.
