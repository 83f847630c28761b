"""Cell-by-cell comparison of DataFrames with the CSV files `sttrack` writes: every number
equal to the last bit (Python's float() parses the CLI's shortest round-trip text exactly),
empty cells as NaN/None, text equal."""

import csv
import math

import numpy as np


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def _same(cell: str, value) -> bool:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return cell == ""
    if isinstance(value, (bool, np.bool_)):
        return cell == ("true" if value else "false")
    if isinstance(value, (int, np.integer)):
        return cell == str(int(value))
    if isinstance(value, (float, np.floating)):
        return cell != "" and float(cell) == float(value)
    return cell == str(value)


def assert_frame_equals_csv(df, path):
    header, rows = read_csv(path)
    assert list(df.columns) == header, (list(df.columns), header)
    assert len(df) == len(rows), (len(df), len(rows))
    for name in header:
        col = df[name].astype(object).tolist()
        j = header.index(name)
        bad = [i for i, r in enumerate(rows) if not _same(r[j], col[i])]
        assert not bad, f"{path.name}: column {name}: {len(bad)} cells differ, first row {bad[0]}: csv `{rows[bad[0]][j]}`, frame {col[bad[0]]!r}"
