"""Reads a sweep's results.parquet and results.csv with pyarrow and pandas and checks they agree.

Usage: python3 read_results.py DIR   (exit 0 and prints `ok N rows` when they agree)
"""
import sys

import pandas as pd
import pyarrow.parquet as pq

d = sys.argv[1]
table = pq.read_table(f"{d}/results.parquet")
df = table.to_pandas()
csv = pd.read_csv(f"{d}/results.csv")
assert list(df.columns) == list(csv.columns), (list(df.columns), list(csv.columns))
assert len(df) == len(csv)
assert (df["case"].to_numpy() == csv["case"].to_numpy()).all()
assert str(table.schema.field("case_seed").type) == "uint64"
ok = df["status"] == "ok"
for col in df.columns[df.columns.get_loc("error") + 1 :]:
    a, b = df.loc[ok, col].to_numpy(float), csv.loc[ok, col].to_numpy(float)
    assert ((a == b) | (pd.isna(a) & pd.isna(b))).all(), col
assert df.loc[~ok, "lead_lag_max_abs"].isna().all()
print(f"ok {len(df)} rows")
