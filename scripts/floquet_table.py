#!/usr/bin/env python3
"""Averaged against Floquet poles of a dataset written with
`[analysis] stability = "both"` (e.g. sweeps/floquet.toml): per configuration
and speed, the frequency and damping of the body modes and the first lag mode
(labels `body.*`, `rotor.lag1.*`; one row per pair, Im ≥ 0; the heading root,
zero in both, left out) in both models,
and the real-part difference, as the Markdown table of docs/model.md §5.4.
Nominal designs only (every scale 1), ok baselines only.

    rotorsweep run sweeps/floquet.toml
    .venv/bin/python scripts/floquet_table.py out/floquet [--speeds 0,40,80,120,140,160]

Prints the table on stdout; exit 2 when the dataset has no Floquet rows.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import polars as pl

sys.path.insert(0, str(Path(__file__).parent))
from rotorsweep_dataset import has_table, table_glob  # noqa: E402


def comparison(folder: Path) -> pl.DataFrame:
    """Averaged and Floquet rows of the nominal designs joined on (baseline, label)."""
    for t in ("baselines", "poles"):
        if not has_table(folder, t):
            raise SystemExit(f"{folder}/{t}: no Parquet part files")
    ok = pl.read_parquet(table_glob(folder, "baselines")).filter(pl.col("status") == "ok")
    poles = pl.read_parquet(table_glob(folder, "poles")).join(ok.select("baseline_key"), on="baseline_key")
    if "stability" not in poles.columns or poles.filter(pl.col("stability") == "floquet").height == 0:
        print(f"{folder}: no Floquet rows (run with [analysis] stability = \"both\")", file=sys.stderr)
        raise SystemExit(2)
    scales = [c for c in poles.columns if c.endswith("_scale")]
    nominal = pl.all_horizontal([pl.col(c) == 1.0 for c in scales]) if scales else pl.lit(True)
    # the heading root (0 in both models up to rounding) is left out
    p = poles.filter(nominal & (pl.col("imag_rad_s") >= 0) & (pl.col("omega_rad_s") > 1e-6)).filter(
        pl.col("label").str.starts_with("body.") | pl.col("label").str.starts_with("rotor.lag1."))
    cols = ["baseline", "configuration", "speed_kt", "label"]
    a = p.filter(pl.col("stability") == "averaged").select(*cols, "omega_rad_s", "zeta", "real_rad_s")
    f = p.filter(pl.col("stability") == "floquet").select(
        "baseline", "label", pl.col("omega_rad_s").alias("omega_f"), pl.col("zeta").alias("zeta_f"),
        pl.col("real_rad_s").alias("real_f"))
    return a.join(f, on=["baseline", "label"], how="inner").with_columns(
        (pl.col("real_f") - pl.col("real_rad_s")).alias("d_real")).sort("configuration", "speed_kt", "omega_rad_s")


def markdown(df: pl.DataFrame) -> str:
    head = ("| configuration | speed (kt) | mode | ω averaged (rad/s) | ζ averaged | ω Floquet (rad/s) "
            "| ζ Floquet | Re λ Floquet − averaged (rad/s) |\n|---|---|---|---|---|---|---|---|")
    rows = [head]
    for r in df.iter_rows(named=True):
        rows.append(f"| {r['configuration']} | {r['speed_kt']:g} | `{r['label']}` | {r['omega_rad_s']:.4g} | "
                    f"{r['zeta']:.4g} | {r['omega_f']:.4g} | {r['zeta_f']:.4g} | {r['d_real']:+.3g} |")
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--speeds", help="comma-separated speeds to keep (kt); default all")
    args = ap.parse_args()
    df = comparison(args.dataset)
    if args.speeds:
        keep = [float(s) for s in args.speeds.split(",")]
        df = df.filter(pl.col("speed_kt").is_in(keep))
    print(markdown(df))
    return 0


if __name__ == "__main__":
    sys.exit(main())
