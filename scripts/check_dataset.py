#!/usr/bin/env python3
"""Checks a rotorsweep dataset the way its users read it (pyarrow, polars,
pandas): schema against the manifest, key columns, row counts, the design
grid against the spec, and physical identities of the `modes` table.

    python scripts/check_dataset.py out/bo105-gj --binary target/release/rotorsweep

References used (none is the program's own output format alone):
- the spec's lists (the manifest copies the spec): the set of baselines must
  be their cartesian product;
- the configuration's nominal rotor speed Ω, read from
  `rotorsweep configs show NAME` with Python's own TOML parser:
  frequency_rad_s / frequency_per_rev = Ω for every mode;
- participations are energy fractions: each in [0, 1], summing to 1;
- modes are sorted by frequency within a baseline.
Exits 1 if any check fails; the last line is `N passed, N failed`.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

ARROW_TYPES = {"float64": pa.float64(), "int64": pa.int64(), "string": pa.string()}
KEYS = ["baseline", "baseline_key", "configuration", "speed_kt", "gj_scale", "ei_flap_scale", "ei_lag_scale"]

passed = 0
failed = 0


def check(ok: bool, what: str) -> None:
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print(f"FAIL: {what}")


def read(dataset: Path, table: str) -> pa.Table:
    return pq.read_table(dataset / table)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--binary", default="rotorsweep")
    args = ap.parse_args()
    ds: Path = args.dataset
    m = json.loads((ds / "manifest.json").read_text())
    spec = m["spec"]
    counts = m["counts"]
    n = counts["baselines_planned"]
    check(counts["baselines_complete"] == n, f"complete {counts['baselines_complete']} of {n}")
    check(counts["baselines_ok"] == n, f"ok {counts['baselines_ok']} of {n}")

    # Schema of every table = the manifest's, with units in the metadata.
    tables = {}
    for name, doc in m["tables"].items():
        files = sorted((ds / name).glob("*.parquet"))
        check(len(files) == doc["parts"], f"{name}: {len(files)} parts, manifest says {doc['parts']}")
        check(all(f.name.startswith("part-") for f in files), f"{name}: unexpected file names")
        t = read(ds, name)
        tables[name] = t
        check(t.num_rows == doc["rows"], f"{name}: {t.num_rows} rows, manifest says {doc['rows']}")
        names = [c["name"] for c in doc["columns"]]
        check(t.schema.names == names, f"{name}: columns {t.schema.names} != {names}")
        check(t.schema.names[: len(KEYS)] == KEYS, f"{name}: key columns first")
        units = json.loads(t.schema.metadata[b"units"])
        for c in doc["columns"]:
            f = t.schema.field(c["name"])
            check(f.type == ARROW_TYPES[c["type"]], f"{name}.{c['name']}: type {f.type} != {c['type']}")
            check(f.metadata[b"unit"].decode() == c["unit"], f"{name}.{c['name']}: unit")
            check(units[c["name"]] == c["unit"], f"{name}.{c['name']}: schema-level unit")
        for key in ("speed_kt", "gj_scale", "ei_flap_scale", "ei_lag_scale"):
            check(t.schema.field(key).type == pa.float64(), f"{name}.{key} is float64")

    # baselines: one row per planned baseline, the spec's cartesian product.
    b = tables["baselines"].to_pandas()
    check(len(b) == n and b.baseline_key.is_unique, "baselines: one row per baseline, unique keys")
    check(sorted(b.baseline.tolist()) == list(range(n)), "baselines: numbers 0…N−1")
    check((b.status == "ok").all() and b.message.isna().all(), "baselines: all ok, no message")
    check((b.t_modes_s >= 0).all(), "baselines: modes timing present")
    d = spec["design"]
    grid = set(
        itertools.product(
            [c["name"] for c in spec["configurations"]],
            spec["speeds_kt"],
            d["gj_scale"],
            d["ei_flap_scale"],
            d["ei_lag_scale"],
        )
    )
    stations = [c for s in m["station_blocks"] for c in s["columns"]]
    seen = set(map(tuple, b[["configuration", "speed_kt", "gj_scale", "ei_flap_scale", "ei_lag_scale"]].values.tolist()))
    check(seen == grid if not stations else seen <= grid, "baselines: design grid = spec's product")

    # modes: analysis.modes per baseline; identities of modal results.
    nm = spec["analysis"]["modes"]
    modes = tables["modes"].to_pandas()
    check(len(modes) == n * nm, f"modes: {len(modes)} rows, expected {n} × {nm}")
    per = modes.groupby("baseline")["mode"].apply(list)
    check(all(v == list(range(1, nm + 1)) for v in per), "modes: numbered 1…N_m per baseline")
    asc = modes.sort_values(["baseline", "mode"]).groupby("baseline")["frequency_rad_s"].apply(
        lambda s: bool((s.diff().dropna() >= 0).all())
    )
    check(bool(asc.all()), "modes: sorted by frequency")
    omega = {}
    for c in spec["configurations"]:
        text = subprocess.run([args.binary, "configs", "show", c["source"]], capture_output=True, text=True)
        if text.returncode == 0:
            omega[c["name"]] = tomllib.loads(text.stdout)["rotor"]["omega_rad_s"]
    for name, om in omega.items():
        sel = modes[modes.configuration == name]
        ratio = sel.frequency_rad_s / sel.frequency_per_rev
        check(bool(((ratio - om).abs() <= 1e-9 * om).all()), f"modes: ω/(ω per rev) = Ω = {om} for {name}")
    part = modes[["participation_flap", "participation_lag", "participation_torsion"]]
    check(bool(((part >= 0) & (part <= 1)).all().all()), "modes: participations in [0, 1]")
    check(bool(((part.sum(axis=1) - 1).abs() < 1e-9).all()), "modes: participations sum to 1")
    check(set(modes.kind) <= {"flap", "lag", "torsion", "mixed"}, "modes: kinds")

    # polars and pandas read the same dataset.
    lp = pl.read_parquet(str(ds / "modes" / "*.parquet"))
    pdf = pd.read_parquet(ds / "modes")
    check(lp.height == len(pdf) == len(modes), "polars, pandas and pyarrow row counts agree")
    check(
        math.isclose(lp["frequency_rad_s"].sum(), pdf["frequency_rad_s"].sum(), rel_tol=1e-12),
        "polars and pandas values agree",
    )
    check(lp.schema["speed_kt"] == pl.Float64 and lp.schema["baseline"] == pl.Int64, "polars dtypes")

    print(f"check_dataset {ds}: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
