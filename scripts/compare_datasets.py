#!/usr/bin/env python3
"""Compares two rotorsweep datasets table by table, row by row, value by value:
the check that a refactor changed no number, or how far two builds, machines or
option sets differ.

    python scripts/compare_datasets.py out/bo105-gj /tmp/before/bo105-gj
    python scripts/compare_datasets.py A B --rtol 1e-12     # tolerate round-off
    python scripts/compare_datasets.py A B --tables poles hq

Every table folder of either dataset is read whole (all Parquet parts, as
polars reads them; `_records/`, the chunk records `rotorsweep verify` checks,
is not a table), timing columns (`t_*_s`) are dropped, and the rows are put
in one order: sorted by the key-like columns (strings, integers, `speed_kt`,
`step` and the design scales), so that thread counts and shards, which change
the order of rows and parts, do not matter. Then every column is compared:
strings, integers and nulls exactly; floats bit for bit by default (NaN equals
NaN), or within |a − b| <= atol + rtol·|b| with `--rtol`/`--atol`. Reported
per table: missing tables or columns, row counts, and per differing column the
number of differences, the largest absolute and relative difference and the
first rows that differ. Exit status 0 when the datasets agree, 1 when they do
not, 2 on bad input. Needs `polars` (`pip install polars pyarrow`).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import polars as pl

KEY_FLOATS = {"speed_kt", "step"}


def read_table(folder: Path) -> pl.DataFrame:
    parts = sorted(folder.rglob("*.parquet"))
    if not parts:
        return pl.DataFrame()
    return pl.concat([pl.read_parquet(p) for p in parts], how="vertical_relaxed")


def tables_of(dataset: Path) -> dict[str, Path]:
    """Table folders (not `_records/`, the chunk records, nor hidden ones)."""
    return {p.name: p for p in sorted(dataset.iterdir()) if p.is_dir() and not p.name.startswith(("_", "."))}


def is_float(dtype: pl.DataType) -> bool:
    return dtype in (pl.Float32, pl.Float64)


def sort_keys(df: pl.DataFrame) -> list[str]:
    return [
        c
        for c, t in df.schema.items()
        if not is_float(t) or c in KEY_FLOATS or c.endswith("_scale")
    ]


def same_float(a: float | None, b: float | None, rtol: float, atol: float) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if rtol == 0.0 and atol == 0.0:
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    return abs(a - b) <= atol + rtol * abs(b)


def compare_table(name: str, a: pl.DataFrame, b: pl.DataFrame, args) -> int:
    """Prints the differences of one table; returns their number."""
    drop = lambda df: df.select([c for c in df.columns if not (c.startswith("t_") and c.endswith("_s"))])
    a, b = drop(a), drop(b)
    problems = 0
    if set(a.columns) != set(b.columns):
        only_a = sorted(set(a.columns) - set(b.columns))
        only_b = sorted(set(b.columns) - set(a.columns))
        print(f"{name}: columns differ: only in A {only_a}, only in B {only_b}")
        problems += len(only_a) + len(only_b)
    columns = [c for c in a.columns if c in b.columns]
    if a.height != b.height:
        print(f"{name}: {a.height} rows in A, {b.height} in B")
        return problems + abs(a.height - b.height)
    if a.height == 0:
        return problems
    keys = [c for c in sort_keys(a) if c in columns]
    a = a.select(columns).sort(keys, maintain_order=True, nulls_last=True)
    b = b.select(columns).sort(keys, maintain_order=True, nulls_last=True)
    for c in columns:
        ta, tb = a.schema[c], b.schema[c]
        if ta != tb:
            print(f"{name}.{c}: type {ta} in A, {tb} in B")
            problems += 1
            continue
        va, vb = a[c].to_list(), b[c].to_list()
        if is_float(ta):
            bad = [i for i, (x, y) in enumerate(zip(va, vb)) if not same_float(x, y, args.rtol, args.atol)]
        else:
            bad = [i for i, (x, y) in enumerate(zip(va, vb)) if x != y]
        if not bad:
            continue
        problems += len(bad)
        line = f"{name}.{c}: {len(bad)} of {a.height} values differ"
        if is_float(ta):
            pairs = [(va[i], vb[i]) for i in bad if va[i] is not None and vb[i] is not None]
            if pairs:
                abs_d = max(abs(x - y) for x, y in pairs)
                rel_d = max(abs(x - y) / abs(y) if y != 0 else math.inf for x, y in pairs)
                line += f"; max |a-b| {abs_d:.3e}, max relative {rel_d:.3e}"
        print(line)
        for i in bad[: args.show]:
            key = ", ".join(f"{k}={a[k][i]}" for k in keys[:6])
            print(f"    row {i} ({key}): A {va[i]!r}  B {vb[i]!r}")
    return problems


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a", type=Path, help="dataset folder A (e.g. out/bo105-gj)")
    p.add_argument("b", type=Path, help="dataset folder B")
    p.add_argument("--rtol", type=float, default=0.0, help="relative tolerance of floats (default 0: bit for bit)")
    p.add_argument("--atol", type=float, default=0.0, help="absolute tolerance of floats (default 0)")
    p.add_argument("--tables", nargs="*", help="compare only these tables")
    p.add_argument("--show", type=int, default=3, help="differing rows shown per column (default 3)")
    args = p.parse_args()
    for d in (args.a, args.b):
        if not d.is_dir():
            print(f"{d}: not a dataset folder", file=sys.stderr)
            return 2
    ta, tb = tables_of(args.a), tables_of(args.b)
    names = sorted(set(ta) | set(tb))
    if args.tables:
        names = [n for n in names if n in args.tables]
    problems = 0
    for name in names:
        if name not in ta or name not in tb:
            print(f"{name}: only in {'A' if name in ta else 'B'}")
            problems += 1
            continue
        a, b = read_table(ta[name]), read_table(tb[name])
        n = compare_table(name, a, b, args)
        problems += n
        print(f"{name}: {a.height} rows, {'identical' if n == 0 else f'{n} differences'}"
              + ("" if args.rtol == 0 and args.atol == 0 else f" (rtol {args.rtol:g}, atol {args.atol:g})"))
    print(f"{'agree' if problems == 0 else 'DIFFER'}: {len(names)} tables, {problems} differences")
    return 0 if problems == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
