"""Compare two trace CSVs (e.g. the Rust one against the numba one).

Usage: python compare_csv.py a.csv b.csv [--tol 1e-9]

Both files need a header line; columns are matched by name (the spec's columns
``t,theta2,theta3,theta2_cmd,theta3_cmd,V2,q2,V3,q3,x_b,x_foot,y_foot,stance``;
extra columns in either file are listed and ignored). Prints, per common column,
the max absolute difference and the first row where it occurs, plus the number
of rows whose stance flag differs. With ``--tol`` the exit status is 1 if any
column's max difference exceeds it (or the row counts differ).

To make the numba trace of a genome:
  python model_numba.py A2 Af2 ts2 tm2 sf2 ss2 A3 Af3 ts3 tm3 sf3 ss3 --out numba.csv
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def load(path):
    """Return (column names, 2-D float array) of a CSV with a header line."""
    with open(path) as f:
        header = [c.strip() for c in f.readline().strip().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {len(header)} names but {data.shape[1]} columns")
    return header, data


def compare(a_path, b_path):
    """Return (rows compared, {column: (max abs diff, row)}, stance mismatches
    or None, notes, whether the row counts agree)."""
    ha, da = load(a_path)
    hb, db = load(b_path)
    notes = []
    if da.shape[0] != db.shape[0]:
        notes.append(
            f"row counts differ: {da.shape[0]} vs {db.shape[0]}; "
            f"comparing the first {min(da.shape[0], db.shape[0])}"
        )
    n = min(da.shape[0], db.shape[0])
    only_a = [c for c in ha if c not in hb]
    only_b = [c for c in hb if c not in ha]
    if only_a or only_b:
        notes.append(f"ignored columns: only in a {only_a}, only in b {only_b}")
    diffs = {}
    for c in ha:
        if c in hb:
            d = np.abs(da[:n, ha.index(c)] - db[:n, hb.index(c)])
            bad = ~np.isfinite(d)
            if bad.any():
                diffs[c] = (float("inf"), int(np.flatnonzero(bad)[0]))
            else:
                diffs[c] = (float(d.max()), int(d.argmax()))
    mismatch = None
    if "stance" in ha and "stance" in hb:
        mismatch = int(np.count_nonzero(da[:n, ha.index("stance")] != db[:n, hb.index("stance")]))
    return n, diffs, mismatch, notes, da.shape[0] == db.shape[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description="Max abs difference per column of two trace CSVs.")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--tol", type=float, help="fail (exit 1) above this difference")
    args = ap.parse_args(argv)
    n, diffs, mismatch, notes, same_len = compare(args.a, args.b)
    for note in notes:
        print("note:", note)
    print(f"{'column':12s} {'max |a-b|':>12s}  at row")
    for c, (d, row) in diffs.items():
        print(f"{c:12s} {d:12.3e}  {row}")
    if mismatch is not None:
        print(f"stance flag differs on {mismatch} of {n} rows")
    if args.tol is not None:
        worst = max((d for d, _ in diffs.values()), default=0.0)
        ok = same_len and worst <= args.tol
        print(f"{'PASS' if ok else 'FAIL'}: worst {worst:.3e} vs tol {args.tol:g}")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
