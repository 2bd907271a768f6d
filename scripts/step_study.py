#!/usr/bin/env python3
"""Finite-difference step study of the sensitivities (the paper's Figs. 2 and 4).

For each configuration and speed of a dataset written with several `fd_steps`
(`rotorsweep run sweeps/step-study.toml`), draws the derivative of the chosen
metrics against the relative FD step (log axis) for `fd_no_retrim` and
`fd_retrim`, with the step-free `semi_analytical` value as a horizontal line,
and prints, per metric and step, the relative difference of each FD method
from the semi-analytical value:

    python scripts/step_study.py out/step-study step-study.png
    python scripts/step_study.py out/step-study fig.png --poles 'torsion1' --absolute

Metrics: ADS-33 ω_BW, τp and D of every axis in `hq_sensitivities`, and the
frequency (1/rev) and damping ratio of the poles whose `label` matches
`--poles` (a regular expression; default: first torsion collective and
regressing, first lag regressing).

Values are per unit relative change of the parameter (the `_rel` columns,
p·∂/∂p: the metric's own unit per 100 % change) unless `--absolute`, which
plots ∂/∂p in SI (per N·m²) as the paper does. The y range covers the
semi-analytical value and the FD values within `--clip`·|semi-analytical| of
it; FD values farther away are drawn at the panel edge as open triangles, so
that truncation and cancellation errors do not flatten the rest.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import polars as pl  # noqa: E402
import polars.selectors as cs  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from rotorsweep_dataset import markdown_table, read_table  # noqa: E402

HQ_METRICS = [("omega_bw", "ω_BW", "rad/s"), ("tau_p", "τp", "s"), ("distance", "D", "rad/s")]
POLE_METRICS = [("omega_per_rev", "ω", "1/rev"), ("zeta", "ζ", "-")]
FD_STYLE = {"fd_no_retrim": dict(marker="o", ls="-"), "fd_retrim": dict(marker="s", ls="--")}
FD_METHODS = list(FD_STYLE)
DEFAULT_POLES = r"torsion1\.(0|regressing)$|lag1\.regressing$"


def hq_derivatives(dataset: Path, parameter: str, element: int, rel: bool) -> pl.DataFrame:
    """Long frame (configuration, speed_kt, metric, unit, method, step, value)
    of the ADS-33 metrics' derivatives of the nominal design."""
    hs = read_table(dataset, "hq_sensitivities").filter(
        (pl.col("parameter") == parameter) & (pl.col("element") == element)
    )
    frames = []
    for col, name, unit in HQ_METRICS:
        src = f"d_{col}_rel" if rel else f"d_{col}"
        frames.append(
            hs.select(
                "baseline", "configuration", "speed_kt", "method", "step", cs.ends_with("_scale"),
                metric=pl.lit(name + " ") + pl.col("axis"),
                unit=pl.lit(unit),
                value=pl.col(src),
            )
        )
    return pl.concat(frames)


def pole_derivatives(dataset: Path, parameter: str, element: int, rel: bool, pattern: str) -> pl.DataFrame:
    """The same long frame for the poles whose label matches `pattern`; a
    conjugate pair counts once (the member with positive imaginary part)."""
    poles = read_table(dataset, "poles").filter(
        pl.col("label").str.contains(pattern) & (pl.col("imag_rad_s") >= 0)
    )
    ps = read_table(dataset, "pole_sensitivities").filter(
        (pl.col("parameter") == parameter) & (pl.col("element") == element)
    ).join(poles.select("baseline", "pole", "omega_per_rev"), on=["baseline", "pole"], how="inner")
    frames = []
    for col, name, unit in POLE_METRICS:
        src = f"d_{col}_rel" if rel else f"d_{col}"
        frames.append(
            ps.select(
                "baseline", "configuration", "speed_kt", "method", "step", cs.ends_with("_scale"),
                metric=pl.lit(name + " ") + pl.col("label"),
                unit=pl.lit(unit),
                value=pl.col(src),
            )
        )
    return pl.concat(frames) if frames else pl.DataFrame()


def relative_differences(d: pl.DataFrame) -> pl.DataFrame:
    """One row per (configuration, speed, metric, step): each FD method's value
    and its relative difference (%) from the semi-analytical value."""
    keys = ["configuration", "speed_kt", "metric"]
    semi = d.filter(pl.col("method") == "semi_analytical").group_by(keys).agg(semi=pl.col("value").first())
    fd = d.filter(pl.col("method").is_in(FD_METHODS))
    wide = fd.pivot(on="method", index=keys + ["step"], values="value", aggregate_function="first")
    for m in FD_METHODS:
        if m not in wide.columns:
            wide = wide.with_columns(pl.lit(None, dtype=pl.Float64).alias(m))
    t = wide.join(semi, on=keys, how="left")
    for m in FD_METHODS:
        t = t.with_columns(((pl.col(m) - pl.col("semi")) / pl.col("semi").abs() * 100).alias(f"{m}_diff_%"))
    t = t.join(d.select("metric", "order").unique(), on="metric", how="left")
    cols = keys + ["step", "semi"] + [c for m in FD_METHODS for c in (m, f"{m}_diff_%")]
    return t.sort(["configuration", "speed_kt", "order", "step"]).select(cols)


def draw_step_panel(ax, d: pl.DataFrame, clip: float) -> None:
    """One metric of one flight condition: FD derivative versus step, the
    semi-analytical value as a horizontal line."""
    semi = d.filter(pl.col("method") == "semi_analytical")["value"].drop_nulls()
    s = float(semi[0]) if len(semi) else None
    if s is not None:
        ax.axhline(s, color="k", lw=1.2, ls=":", label="semi-analytical")
    # y range: the semi-analytical value and every FD value within
    # semi ± clip·|semi|; values outside go to the panel edge as open triangles
    window = (s - clip * abs(s), s + clip * abs(s)) if (s is not None and clip > 0 and s != 0) else None
    fd = d.filter(pl.col("method").is_in(FD_METHODS) & pl.col("value").is_not_null())["value"].to_list()
    inside = [v for v in fd if window is None or window[0] <= v <= window[1]] + ([s] if s is not None else [])
    lo, hi = (min(inside), max(inside)) if inside else (-1.0, 1.0)
    pad = max(0.1 * (hi - lo), 1e-3 * max(abs(lo), abs(hi)), 1e-300)
    lo, hi = lo - pad, hi + pad
    for m in FD_METHODS:
        g = d.filter((pl.col("method") == m) & pl.col("value").is_not_null()).sort("step")
        if g.is_empty():
            continue
        x, y = g["step"].to_list(), g["value"].to_list()
        yc = [min(max(v, lo), hi) for v in y]
        line = ax.plot(x, yc, label=m.replace("_", " "), **FD_STYLE[m])[0]
        out = [(xi, yi) for xi, yi, v in zip(x, yc, y) if v != yi]
        if out:
            ax.plot(*zip(*out), ls="none", marker="^", mfc="none", ms=9, color=line.get_color())
    ax.set_ylim(lo, hi)
    ax.set_xscale("log")
    ax.grid(True, which="both", alpha=0.3)


def step_study_figure(d: pl.DataFrame, png: Path, clip: float, rel: bool, parameter: str) -> None:
    """Rows: metrics; columns: (configuration, speed)."""
    conds = d.select("configuration", "speed_kt").unique().sort(["configuration", "speed_kt"]).rows()
    metrics = d.select("metric", "unit", "order").unique().sort("order").select("metric", "unit").rows()
    fig, axes = plt.subplots(len(metrics), len(conds), figsize=(5 * len(conds), 2.3 * len(metrics)),
                             squeeze=False, sharex=True)
    per = f"{parameter}/{parameter}" if rel else f"{parameter} [N·m²]"
    for j, (config, speed) in enumerate(conds):
        for i, (metric, unit) in enumerate(metrics):
            ax = axes[i][j]
            sel = d.filter((pl.col("configuration") == config) & (pl.col("speed_kt") == speed)
                           & (pl.col("metric") == metric))
            draw_step_panel(ax, sel, clip)
            ax.set_title(f"{config} {speed:g} kt: ∂{metric}", fontsize=8)
            ax.set_ylabel(f"[{unit}] / ∂{per}" if rel else f"[{unit}] / {per}", fontsize=7)
            if i == len(metrics) - 1:
                ax.set_xlabel("relative FD step Δp/p")
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def nominal_design(df: pl.DataFrame) -> pl.DataFrame:
    """Rows of baselines whose every design value (uniform and station-wise
    scales) is 1."""
    cond = pl.lit(True)
    for c in df.columns:
        if c.endswith("_scale"):
            cond = cond & ((pl.col(c) - 1.0).abs() < 1e-12)
    return df.filter(cond)


def load(dataset: Path, parameter: str, element: int, rel: bool, poles: str) -> pl.DataFrame:
    """Long frame of every chosen metric's derivative at the nominal design."""
    hq = nominal_design(hq_derivatives(dataset, parameter, element, rel))
    pd = nominal_design(pole_derivatives(dataset, parameter, element, rel, poles))
    d = pl.concat([hq, pd], how="vertical_relaxed")
    # metrics in a fixed order: ADS-33 ones by axis, then poles by label
    names = d.select("metric").unique()["metric"].to_list()
    rank = {n: i for i, (_, n, _) in enumerate(HQ_METRICS + POLE_METRICS)}
    order = sorted(names, key=lambda m: (rank[m.split(" ", 1)[0]] >= len(HQ_METRICS), m.split(" ", 1)[1],
                                         rank[m.split(" ", 1)[0]]))
    return d.with_columns(order=pl.col("metric").replace_strict({m: i for i, m in enumerate(order)}))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dataset", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--parameter", default="GJ", choices=["GJ", "EI_flap", "EI_lag"])
    ap.add_argument("--element", type=int, default=0, help="0 = spanwise-uniform change (default)")
    ap.add_argument("--poles", default=DEFAULT_POLES, help="regex on pole labels (default: %(default)s)")
    ap.add_argument("--absolute", action="store_true", help="plot ∂/∂p in SI instead of p·∂/∂p")
    ap.add_argument("--clip", type=float, default=3.0,
                    help="clip FD values to semi ± CLIP·|semi| (0: no clipping; default %(default)s)")
    a = ap.parse_args()
    d = load(a.dataset, a.parameter, a.element, not a.absolute, a.poles)
    if d.is_empty():
        sys.exit(f"{a.dataset}: no {a.parameter} element-{a.element} sensitivities at the nominal design")
    step_study_figure(d, a.png, a.clip, not a.absolute, a.parameter)
    t = relative_differences(d)
    kind = "∂/∂p (SI)" if a.absolute else "p·∂/∂p"
    print(f"# {a.parameter} element {a.element}: {kind}; diff = (FD − semi)/|semi| in %\n")
    for (config, speed), g in t.group_by(["configuration", "speed_kt"], maintain_order=True):
        print(f"## {config} {speed:g} kt\n")
        for (metric,), gm in g.group_by(["metric"], maintain_order=True):
            print(f"### {metric}\n")
            fmt = {c: ("{:+.2f}" if c.endswith("%") else "{:.5g}") for c in gm.columns}
            fmt["step"] = "{:.0e}"
            print(markdown_table(gm.drop("configuration", "speed_kt", "metric"), fmt) + "\n")
    print(f"wrote {a.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
