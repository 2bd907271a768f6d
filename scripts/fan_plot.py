#!/usr/bin/env python3
"""Fan plot (Campbell diagram) of a configuration's rotating blade modes.

Reads the CSV written by

    rotorsweep modes --config bo105 --rotor-speed 0.2:1.2:0.05 --format csv > fan.csv

and draws natural frequency against rotor speed, both as fractions of the
nominal rotor speed, with the 1/rev … 6/rev lines, one colour per mode kind:

    python scripts/fan_plot.py fan.csv fan.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import polars as pl  # noqa: E402

COLOURS = {"flap": "tab:blue", "lag": "tab:green", "torsion": "tab:red", "mixed": "tab:gray"}


def main(csv_path: str, png_path: str) -> None:
    df = pl.read_csv(csv_path)
    required = {"rotor_speed_fraction", "branch", "frequency_per_rev", "kind", "configuration"}
    missing = required - set(df.columns)
    if missing:
        sys.exit(f"{csv_path}: missing columns {sorted(missing)} (write it with `rotorsweep modes --format csv`)")
    # frequency in units of the nominal rotor speed: (ω/Ω)·(Ω/Ω₀)
    df = df.with_columns((pl.col("frequency_per_rev") * pl.col("rotor_speed_fraction")).alias("omega_over_nominal"))
    fig, ax = plt.subplots(figsize=(7, 6))
    s = df["rotor_speed_fraction"]
    x = [0.0, float(s.max()) * 1.05]
    ymax = float(df["omega_over_nominal"].max()) * 1.05
    for n in range(1, 7):
        ax.plot(x, [0, n * x[1]], color="0.8", lw=0.8, zorder=0)
        # the label inside the frame, where the line leaves it: the right edge, or the top
        if n * x[1] <= ymax:
            ax.annotate(f"{n}/rev", (x[1], n * x[1]), xytext=(-2, 2), textcoords="offset points",
                        ha="right", va="bottom", fontsize=7, color="0.5")
        else:
            ax.annotate(f"{n}/rev", (ymax / n, ymax), xytext=(-3, -2), textcoords="offset points",
                        ha="right", va="top", fontsize=7, color="0.5")
    # `branch` follows one physical mode across rotor speeds (shape correlation)
    for branch in sorted(df["branch"].unique()):
        d = df.filter(pl.col("branch") == branch).sort("rotor_speed_fraction")
        nominal = d.filter((pl.col("rotor_speed_fraction") - 1.0).abs() < 1e-9)
        kind = (nominal if nominal.height else d.tail(1))["kind"][0]
        ax.plot(d["rotor_speed_fraction"], d["omega_over_nominal"], "-o", ms=2.5,
                color=COLOURS.get(kind, "k"), label=f"{kind} (branch {branch})")
    ax.axvline(1.0, color="k", ls=":", lw=0.8)
    ax.set_xlim(0, x[1])
    ax.set_ylim(0, ymax)
    ax.set_xlabel("rotor speed Ω / Ω₀")
    ax.set_ylabel("natural frequency ω / Ω₀")
    ax.set_title(f"Fan plot: {df['configuration'][0]}")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(png_path, dpi=130)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
