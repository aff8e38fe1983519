#!/usr/bin/env python3
"""Reads a `stickslip sweep --format parquet` file with pyarrow (and pandas
if present): prints its rows, columns, schema and metadata keys, and, given
the CSV of the same sweep, checks its cells against the CSV's.

    python3 scripts/read_parquet.py DIR/sweep.parquet [DIR2/sweep.csv]

Exits 0 with a "skipped: pyarrow not installed" line where pyarrow is
absent (CI does not install it), 1 when a value disagrees with the CSV.
"""

import csv
import json
import math
import sys


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        import pyarrow.parquet as pq
    except ImportError:
        print("skipped: pyarrow not installed")
        return 0
    path = argv[1]
    table = pq.read_table(path)
    meta = pq.read_metadata(path)
    print(f"{path}: {table.num_rows} rows, {table.num_columns} columns, {meta.num_row_groups} row groups")
    print(table.schema.to_string(show_schema_metadata=False))
    kv = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    print("metadata:", json.dumps({k: (v if len(v) < 60 else v[:57] + "...") for k, v in kv.items()}))
    try:
        import pandas  # noqa: F401

        frame = table.to_pandas()
        print("pandas dtypes:", ", ".join(f"{c}={t}" for c, t in frame.dtypes.items()))
        print(frame.head(3).to_string())
    except ImportError:
        print("pandas not installed: pyarrow only")
    if len(argv) == 3:
        return check_against_csv(table, argv[2])
    return 0


def check_against_csv(table, csv_path):
    """Every cell of up to 100 000 rows (an even sample beyond): numbers to the
    CSV's 12 significant digits, null exactly where the CSV cell is empty."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    if header != table.column_names:
        print(f"FAIL: columns {table.column_names} != CSV header {header}")
        return 1
    if len(body) != table.num_rows:
        print(f"FAIL: {table.num_rows} rows != {len(body)} CSV rows")
        return 1
    step = max(1, len(body) // 100_000)
    columns = {name: table.column(name).to_pylist() for name in header}
    checked = 0
    for i in range(0, len(body), step):
        for name, cell in zip(header, body[i]):
            value = columns[name][i]
            if cell == "":
                ok = value is None
            elif isinstance(value, bool):
                ok = cell == ("true" if value else "false")
            elif isinstance(value, int):
                ok = int(cell) == value
            else:
                ok = value is not None and math.isclose(float(cell), value, rel_tol=1e-11, abs_tol=0.0)
            if not ok:
                print(f"FAIL: row {i} column {name}: parquet {value!r}, CSV {cell!r}")
                return 1
            checked += 1
    print(f"checked {checked} cells of {len(range(0, len(body), step))} rows against {csv_path}: all agree")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
