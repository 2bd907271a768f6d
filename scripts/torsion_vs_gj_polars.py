#!/usr/bin/env python3
"""First torsion frequency versus the GJ scale, one line per speed, read with
polars (the paper's study: `rotorsweep run sweeps/bo105-gj.toml`).

    python scripts/torsion_vs_gj_polars.py out/bo105-gj torsion_polars.png

The torsion mode of a baseline is the lowest mode whose `kind` is `torsion`,
or, where none is classified so, the mode with the largest torsion
participation."""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import polars as pl

sys.path.insert(0, str(Path(__file__).parent))
from rotorsweep_dataset import table_glob  # noqa: E402


def first_torsion(dataset: Path) -> pl.DataFrame:
    modes = pl.scan_parquet(table_glob(dataset, "modes"))
    ok = (
        pl.scan_parquet(table_glob(dataset, "baselines"))
        .filter(pl.col("status") == "ok")
        .select("baseline_key")
    )
    ranked = modes.join(ok, on="baseline_key").with_columns(
        is_torsion=(pl.col("kind") == "torsion"),
    )
    torsion = (
        ranked.sort(["baseline", "is_torsion", "participation_torsion", "mode"], descending=[False, True, True, False])
        .group_by("baseline", maintain_order=True)
        .first()
    )
    return torsion.select("configuration", "speed_kt", "gj_scale", "mode", "frequency_per_rev").sort(
        ["configuration", "speed_kt", "gj_scale"]
    ).collect()


def main() -> None:
    dataset = Path(sys.argv[1] if len(sys.argv) > 1 else "out/bo105-gj")
    png = Path(sys.argv[2] if len(sys.argv) > 2 else "torsion_vs_gj_polars.png")
    df = first_torsion(dataset)
    fig, ax = plt.subplots(figsize=(6, 4))
    for (config, speed), group in df.group_by(["configuration", "speed_kt"], maintain_order=True):
        ax.plot(group["gj_scale"], group["frequency_per_rev"], marker="o", label=f"{config} {speed:g} kt")
    ax.set_xlabel("GJ scale")
    ax.set_ylabel("first torsion frequency (1/rev)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(df)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
