#!/usr/bin/env python3
"""First torsion frequency versus the GJ scale, one line per speed, read with
pandas (pyarrow engine; it reads a table folder as one dataset and skips the
hidden temporary parts).

    python scripts/torsion_vs_gj_pandas.py out/bo105-gj torsion_pandas.png
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd


def first_torsion(dataset: Path) -> pd.DataFrame:
    modes = pd.read_parquet(dataset / "modes")
    baselines = pd.read_parquet(dataset / "baselines", columns=["baseline_key", "status"])
    modes = modes.merge(baselines[baselines.status == "ok"][["baseline_key"]], on="baseline_key")
    modes["is_torsion"] = modes["kind"] == "torsion"
    ranked = modes.sort_values(
        ["baseline", "is_torsion", "participation_torsion", "mode"], ascending=[True, False, False, True]
    )
    torsion = ranked.groupby("baseline", sort=True).head(1)
    return torsion[["configuration", "speed_kt", "gj_scale", "mode", "frequency_per_rev"]].sort_values(
        ["configuration", "speed_kt", "gj_scale"]
    ).reset_index(drop=True)


def main() -> None:
    dataset = Path(sys.argv[1] if len(sys.argv) > 1 else "out/bo105-gj")
    png = Path(sys.argv[2] if len(sys.argv) > 2 else "torsion_vs_gj_pandas.png")
    df = first_torsion(dataset)
    fig, ax = plt.subplots(figsize=(6, 4))
    for (config, speed), group in df.groupby(["configuration", "speed_kt"]):
        ax.plot(group["gj_scale"], group["frequency_per_rev"], marker="o", label=f"{config} {speed:g} kt")
    ax.set_xlabel("GJ scale")
    ax.set_ylabel("first torsion frequency (1/rev)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(df.to_string(index=False))
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
