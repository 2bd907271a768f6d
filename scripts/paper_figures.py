#!/usr/bin/env python3
"""The paper's figures from rotorsweep datasets (Fusato & Celi, Figs. 2-5 and
more), one PNG per figure in --out:

    rotorsweep run sweeps/paper-bo105.toml && rotorsweep run sweeps/step-study.toml
    rotorsweep modes --config bo105 --rotor-speed 0.2:1.2:0.05 --format csv > fan.csv
    python scripts/paper_figures.py out/paper-bo105 out/paper-uh60 out/step-study \
        --fan fan.csv --out fig/

Per configuration, from the baselines where only GJ varies (every other design
value 1):
- `{config}_bandwidth_vs_gj.png`: ω_BW, ω_BW,phase and ω_BW,gain versus GJ/GJ0,
  one panel per axis and speed (Figs. 3 and 5, top);
- `{config}_tau_p_vs_gj.png`, `{config}_distance_vs_gj.png`: τp and the
  distance D from the Level 1 boundary (Figs. 3 and 5, middle and bottom);
  with `hq_sensitivities`, short tangents from the semi-analytical derivative
  at each design point show how far a linear extrapolation holds; a dashed
  red line marks where the metric switches branch (ω_BW between phase and
  gain bandwidth, τp between its two phase fits), a dotted one any other
  jump (a change far beyond the tangents); every panel has a legend;
- `{config}_ads33_chart.png`: ω_BW versus τp on the Level 1/2 and 2/3
  boundaries of data/ads33/*.toml (their axis, regime and MTE), one marker
  per design point coloured by GJ/GJ0;
- `{config}_{speed}kt_pole_loci.png`: poles (imaginary ≥ 0) versus GJ/GJ0,
  coloured by GJ, each physical pole (`label`) joined across the GJ values;
  all poles and a zoom on the body/low-frequency ones;
- `{config}_gj_sensitivities.png` (with `hq_sensitivities`): ∂ω_BW, ∂τp, ∂D per
  unit relative GJ change by each method versus GJ/GJ0 (Tables 1 and 2 over the
  whole range);
- `step_study_{config}.png` for every dataset with more than one FD step
  (scripts/step_study.py; Figs. 2 and 4);
- `fan_{stem}.png` for every --fan CSV (scripts/fan_plot.py).
The ADS-33 boundaries shipped are unverified recollections (see their files):
the chart says so in its title.
"""
from __future__ import annotations

import argparse
import json
import sys
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import polars as pl  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import fan_plot  # noqa: E402
import step_study  # noqa: E402
from rotorsweep_dataset import has_table, read_table  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
AXES = ["pitch", "roll"]
METHOD_STYLE = {
    "semi_analytical": dict(marker="o", ls="-", color="k"),
    "fd_no_retrim": dict(marker="x", ls="--", color="tab:blue"),
    "fd_retrim": dict(marker="s", ls=":", color="tab:red", mfc="none"),
}


# ----------------------------------------------------------------- data


ROW_KEYS = {
    "hq": ["axis"],
    "poles": ["pole"],
    "hq_sensitivities": ["axis", "parameter", "element", "method", "step"],
    "pole_sensitivities": ["pole", "parameter", "element", "method", "step"],
}


def load(datasets: list[Path], table: str) -> pl.DataFrame | None:
    """One table over several datasets (rows of ok baselines), or None. A
    baseline in several datasets counts once (by `baseline_key`; `baseline`
    numbers are per dataset, so nothing below groups by them)."""
    frames = [read_table(d, table) for d in datasets if has_table(d, table)]
    if not frames:
        return None
    df = pl.concat(frames, how="diagonal_relaxed")
    return df.unique(subset=["baseline_key"] + ROW_KEYS.get(table, []), keep="first", maintain_order=True)


def gj_only(df: pl.DataFrame) -> pl.DataFrame:
    """Rows whose design differs from nominal in gj_scale alone."""
    cond = pl.lit(True)
    for c in df.columns:
        if c.endswith("_scale") and c != "gj_scale":
            cond = cond & ((pl.col(c) - 1.0).abs() < 1e-12)
    return df.filter(cond)


def fd_step_count(dataset: Path) -> int:
    m = json.loads((dataset / "manifest.json").read_text())
    return len(m.get("spec", {}).get("sensitivities", {}).get("fd_steps", []))


def semi_uniform(hs: pl.DataFrame | None) -> pl.DataFrame | None:
    """Semi-analytical GJ sensitivities of the uniform change (element 0)."""
    if hs is None:
        return None
    s = hs.filter((pl.col("parameter") == "GJ") & (pl.col("element") == 0)
                  & (pl.col("method") == "semi_analytical"))
    return s if s.height else None


def boundaries(folder: Path) -> list[dict]:
    """Every [[boundary]] of the ADS-33 files, with the file's name and
    `verified` flag."""
    out = []
    for f in sorted(folder.glob("*.toml")):
        doc = tomllib.loads(f.read_text())
        for b in doc.get("boundary", []):
            out.append(dict(b, file=f.name, verified=doc.get("verified", False)))
    return out


# ------------------------------------------------------------ drawing


def panel_grid(nrows: int, ncols: int, w: float = 4.2, h: float = 3.0):
    fig, axes = plt.subplots(nrows, ncols, figsize=(w * ncols, h * nrows), squeeze=False)
    return fig, axes


def draw_tangents(ax, g: pl.DataFrame, value: str, sens: pl.DataFrame | None, dcol: str, color,
                  label: str = "tangent (semi-analytical)") -> None:
    """Short tangent lines m + (∂m/∂s)·Δs at each design point, from the
    semi-analytical p·∂m/∂p (= s·∂m/∂s for a uniform scale s); the first
    carries `label` for the legend."""
    if sens is None:
        return
    j = g.join(sens.select("baseline_key", *([c for c in ("axis",) if c in g.columns]), dcol),
               on=["baseline_key"] + (["axis"] if "axis" in g.columns else []), how="inner")
    half = 0.06
    for s, m, d in zip(j["gj_scale"], j[value], j[dcol]):
        if m is None or d is None:
            continue
        slope = d / s
        ax.plot([s - half, s + half], [m - slope * half, m + slope * half], color=color, lw=2.2, alpha=0.45,
                label=label)
        label = None


SWITCH_NAMES = {"limited_by": "ω_BW limited by", "phase_fit": "τp phase fit"}


def mark_switches(ax, g: pl.DataFrame, columns: list[str]) -> None:
    """A dashed red line between consecutive GJ values where one of the
    categorical `columns` changes (the metric jumps there: the bandwidth
    switches between phase and gain, τp between the two-point rule and the
    least-squares fit), labelled with the change."""
    g = g.sort("gj_scale")
    seen = set()
    for c in columns:
        if c not in g.columns:
            continue
        xs, vs = g["gj_scale"].to_list(), g[c].to_list()
        for (x0, v0), (x1, v1) in zip(zip(xs, vs), zip(xs[1:], vs[1:])):
            if v0 is None or v1 is None or v0 == v1:
                continue
            text = f"{SWITCH_NAMES.get(c, c)}: {v0} → {v1}"
            ax.axvline(0.5 * (x0 + x1), color="tab:red", ls="--", lw=1.0, alpha=0.8,
                       label=None if text in seen else text)
            seen.add(text)


def mark_not_smooth(ax, g: pl.DataFrame, column: str) -> None:
    """A red ring on every design whose `hq` row has `smooth = false`: a switch
    of a metric lies within the sweep's step (its `switch_margin_*` columns),
    so it may jump to its neighbour and its tangent describes one side only."""
    if "smooth" not in g.columns:
        return
    f = g.filter(~pl.col("smooth") & pl.col(column).is_not_null())
    if f.height:
        ax.scatter(f["gj_scale"], f[column], s=70, facecolor="none", edgecolor="tab:red", lw=1.2,
                   zorder=5, label="not smooth (switch within the step)")


def save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")
    return path


def bandwidth_vs_gj(hq: pl.DataFrame, sens: pl.DataFrame | None, config: str, out: Path) -> Path:
    """ω_BW, ω_BW,phase and ω_BW,gain versus GJ/GJ0 per axis and speed."""
    d = hq.filter(pl.col("configuration") == config)
    speeds = sorted(d["speed_kt"].unique())
    fig, axes = panel_grid(len(AXES), len(speeds))
    for i, axis in enumerate(AXES):
        for j, v in enumerate(speeds):
            ax = axes[i][j]
            g = d.filter((pl.col("axis") == axis) & (pl.col("speed_kt") == v)).sort("gj_scale")
            ax.plot(g["gj_scale"], g["omega_bw_phase_rad_s"], "-^", color="tab:blue", ms=4, label="ω_BW,phase")
            ax.plot(g["gj_scale"], g["omega_bw_gain_rad_s"], "-v", color="tab:orange", ms=4, label="ω_BW,gain")
            ax.plot(g["gj_scale"], g["omega_bw_rad_s"], "-", color="k", lw=2.5, alpha=0.35, label="ω_BW")
            draw_tangents(ax, g.filter(pl.col("limited_by") == "phase"), "omega_bw_phase_rad_s", sens,
                          "d_omega_bw_phase_rel", "tab:blue", "tangent of ω_BW,phase (semi-analytical)")
            draw_tangents(ax, g.filter(pl.col("limited_by") == "gain"), "omega_bw_gain_rad_s", sens,
                          "d_omega_bw_gain_rel", "tab:orange", "tangent of ω_BW,gain (semi-analytical)")
            mark_switches(ax, g, ["limited_by"])
            mark_not_smooth(ax, g, "omega_bw_rad_s")
            ax.set_title(f"{config} {axis}, {v:g} kt", fontsize=9)
            ax.set_xlabel("GJ / GJ0")
            ax.set_ylabel("bandwidth (rad/s)")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=6)  # every panel: tangents and switches differ between panels
    return save(fig, out / f"{config}_bandwidth_vs_gj.png")


def mark_jumps(ax, g: pl.DataFrame, value: str, sens: pl.DataFrame | None, dcol: str) -> None:
    """A dotted red line between consecutive GJ values where the metric
    changes by more than 4× what the semi-analytical tangents at both ends
    predict and by more than 10 % of its range: a discontinuity the
    categorical columns do not name (e.g. the distance D measured to another
    boundary segment)."""
    if sens is None:
        return
    j = g.join(sens.select("baseline_key", *([c for c in ("axis",) if c in g.columns]), dcol),
               on=["baseline_key"] + (["axis"] if "axis" in g.columns else []), how="left").sort("gj_scale")
    xs, ms, ds = j["gj_scale"].to_list(), j[value].to_list(), j[dcol].to_list()
    valid = [m for m in ms if m is not None]
    if len(valid) < 2:
        return
    span = max(valid) - min(valid)
    label = "jump: change ≫ tangents"
    for k in range(len(xs) - 1):
        m0, m1, d0, d1 = ms[k], ms[k + 1], ds[k], ds[k + 1]
        if None in (m0, m1, d0, d1):
            continue
        dx = xs[k + 1] - xs[k]
        predicted = max(abs(d0 / xs[k]), abs(d1 / xs[k + 1])) * dx
        if abs(m1 - m0) > 4.0 * predicted and abs(m1 - m0) > 0.1 * span:
            ax.axvline(0.5 * (xs[k] + xs[k + 1]), color="tab:red", ls=":", lw=1.2, label=label)
            label = None


def metric_vs_gj(hq: pl.DataFrame, sens: pl.DataFrame | None, config: str, column: str, dcol: str,
                 ylabel: str, name: str, out: Path, switches: list[str]) -> Path:
    """One hq column versus GJ/GJ0 per axis and speed, with tangents and a
    mark where one of the `switches` columns changes."""
    d = hq.filter(pl.col("configuration") == config)
    speeds = sorted(d["speed_kt"].unique())
    fig, axes = panel_grid(len(AXES), len(speeds))
    for i, axis in enumerate(AXES):
        for j, v in enumerate(speeds):
            ax = axes[i][j]
            g = d.filter((pl.col("axis") == axis) & (pl.col("speed_kt") == v)).sort("gj_scale")
            ax.plot(g["gj_scale"], g[column], "-o", color="k", ms=4, label=ylabel.split(" (")[0])
            draw_tangents(ax, g, column, sens, dcol, "tab:green")
            mark_switches(ax, g, switches)
            mark_jumps(ax, g, column, sens, dcol)
            mark_not_smooth(ax, g, column)
            ax.axhline(0, color="0.6", lw=0.8)
            ax.set_title(f"{config} {axis}, {v:g} kt", fontsize=9)
            ax.set_xlabel("GJ / GJ0")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=6)
    return save(fig, out / f"{config}_{name}_vs_gj.png")


def tau_p_vs_gj(hq, sens, config, out):
    """Phase delay τp versus GJ/GJ0."""
    return metric_vs_gj(hq, sens, config, "tau_p_s", "d_tau_p_rel", "phase delay τp (s)", "tau_p", out,
                        ["phase_fit"])


def distance_vs_gj(hq, sens, config, out):
    """Distance D from the Level 1 boundary versus GJ/GJ0 (positive inside Level 1)."""
    return metric_vs_gj(hq, sens, config, "distance_level1", "d_distance_rel",
                        "distance D from Level 1 (scaled, + inside)", "distance", out,
                        ["limited_by", "phase_fit"])


def draw_boundary(ax, b: dict, xmax: float) -> None:
    """A Level boundary polyline, extended by a horizontal ray to xmax."""
    xs = [p["omega"] for p in b["points"]]
    ys = [p["tau_p"] for p in b["points"]]
    if xs[-1] < xmax:
        xs.append(xmax)
        ys.append(ys[-1])
    style = dict(color="k", lw=1.6) if b["level"] == 1 else dict(color="0.45", lw=1.2, ls="--")
    ax.plot(xs, ys, **style, label=f"Level {b['level']}/{b['level'] + 1} boundary")


def ads33_chart(hq: pl.DataFrame, bounds: list[dict], config: str, out: Path) -> Path:
    """ω_BW versus τp with the Level boundaries, per axis and regime."""
    d = hq.filter((pl.col("configuration") == config) & pl.col("omega_bw_rad_s").is_not_null()
                  & pl.col("tau_p_s").is_not_null())
    panels = d.select("axis", "regime", "mte").unique().sort(["axis", "regime"], descending=[False, True]).rows()
    ncols = max(1, d["regime"].n_unique())
    nrows = -(-len(panels) // ncols)
    fig, grid = panel_grid(nrows, ncols, w=5.2, h=4.2)
    axes = [[a for row in grid for a in row]]
    lo, hi = float(d["gj_scale"].min()), float(d["gj_scale"].max())
    markers = dict(zip(sorted(d["speed_kt"].unique()), "os^Dvp"))
    verified = True
    for k, (axis, regime, mte) in enumerate(panels):
        ax = axes[0][k]
        g = d.filter((pl.col("axis") == axis) & (pl.col("regime") == regime))
        xmax = max(6.0, float(g["omega_bw_rad_s"].max()) * 1.1)
        seen = set()
        for b in bounds:
            if (b["axis"], b["regime"], b["mte"]) == (axis, regime, mte):
                verified &= bool(b["verified"])
                draw_boundary(ax, b, xmax)
                seen.add(b["level"])
        sc = None
        for v, gv in g.group_by("speed_kt", maintain_order=True):
            sc = ax.scatter(gv["omega_bw_rad_s"], gv["tau_p_s"], c=gv["gj_scale"], cmap="viridis",
                            vmin=lo, vmax=hi, marker=markers[v[0]], edgecolor="k", lw=0.4, s=36,
                            label=f"{v[0]:g} kt")
        nominal = g.filter((pl.col("gj_scale") - 1.0).abs() < 1e-12)
        # nominal GJ: a black square (a red ring means "not smooth" in the other figures)
        ax.scatter(nominal["omega_bw_rad_s"], nominal["tau_p_s"], s=120, marker="s", facecolor="none",
                   edgecolor="k", lw=1.2, label="GJ0 (nominal)")
        if not seen:
            ax.text(0.5, 0.5, "no boundary for this\naxis / regime / MTE", transform=ax.transAxes,
                    ha="center", color="r")
        ax.set_xlim(0, xmax)
        tmax = max(0.35, float(g["tau_p_s"].max()) * 1.15)
        ax.set_ylim(min(0.0, float(g["tau_p_s"].min()) * 1.15), tmax)
        ax.set_xlabel("bandwidth ω_BW (rad/s)")
        ax.set_ylabel("phase delay τp (s)")
        ax.set_title(f"{config} {axis}, {regime}\n{mte}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, loc="best")
        if sc is not None:
            fig.colorbar(sc, ax=ax, label="GJ / GJ0")
    if not verified:
        fig.suptitle("ADS-33 boundaries: UNVERIFIED recollections (data/ads33), illustrative only",
                     fontsize=9, color="r")
    return save(fig, out / f"{config}_ads33_chart.png")


def pole_tracks(p: pl.DataFrame) -> pl.DataFrame:
    """A `track` per physical pole: the label, plus the rank by imaginary
    part where several poles of a baseline share a label."""
    p = p.filter(pl.col("imag_rad_s") >= 0).sort(["baseline_key", "label", "imag_rad_s"],
                                                  descending=[False, False, True])
    p = p.with_columns(rank=pl.col("pole").cum_count().over(["baseline_key", "label"]))
    return p.with_columns(track=pl.col("label") + pl.when(pl.col("rank") > 1)
                          .then(pl.format("#{}", pl.col("rank"))).otherwise(pl.lit("")))


def pole_loci(poles: pl.DataFrame, config: str, speed: float, out: Path, zooms=(15.0, 1.0)) -> Path:
    """Poles versus GJ/GJ0 in the complex plane: all, and |λ| below each zoom (rad/s)."""
    p = pole_tracks(poles.filter((pl.col("configuration") == config) & (pl.col("speed_kt") == speed)))
    lo, hi = float(p["gj_scale"].min()), float(p["gj_scale"].max())
    fig, axes = panel_grid(1, 1 + len(zooms), w=6.0, h=5.5)
    limits = (None,) + tuple(zooms)
    for k, ax in enumerate(axes[0]):
        zoom = limits[k] if k else limits[1]
        q = p if k == 0 else p.filter(pl.col("omega_rad_s") < limits[k])
        track_label = "one pole (label) across GJ"
        for (track,), g in q.group_by(["track"], maintain_order=True):
            g = g.sort("gj_scale")
            ax.plot(g["real_rad_s"], g["imag_rad_s"], "-", color="0.6", lw=0.8, zorder=1, label=track_label)
            track_label = None
            nominal = g.filter((pl.col("gj_scale") - 1.0).abs() < 1e-12)
            if nominal.height and (k > 0 or track.startswith("rotor.torsion") or g["omega_rad_s"].max() > zoom):
                ax.annotate(track.replace("rotor.", ""), (nominal["real_rad_s"][0], nominal["imag_rad_s"][0]),
                            fontsize=5, color="0.3", xytext=(3, 2), textcoords="offset points")
        sc = ax.scatter(q["real_rad_s"], q["imag_rad_s"], c=q["gj_scale"], cmap="viridis", vmin=lo, vmax=hi,
                        s=12, zorder=2, label="pole at one GJ (colour: GJ / GJ0)")
        ax.axvline(0, color="k", lw=0.8)
        ax.legend(fontsize=6, loc="upper left")
        ax.set_xlabel("real (rad/s)")
        ax.set_ylabel("imaginary (rad/s)")
        ax.set_title(f"{config} {speed:g} kt: poles vs GJ" + ("" if k == 0 else f" (|λ| < {limits[k]:g} rad/s)"),
                     fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.colorbar(sc, ax=axes[0][-1], label="GJ / GJ0")
    return save(fig, out / f"{config}_{speed:g}kt_pole_loci.png")


def gj_sensitivities(hs: pl.DataFrame, config: str, out: Path) -> Path:
    """p·∂m/∂p of ω_BW, τp and D by method versus GJ/GJ0 (uniform change)."""
    d = hs.filter((pl.col("configuration") == config) & (pl.col("parameter") == "GJ") & (pl.col("element") == 0))
    # one FD step per method: the one closest to 1e-4
    d = d.with_columns(dist=(pl.col("step").log10() + 4).abs())
    d = d.filter(pl.col("step").is_null() | (pl.col("dist") == pl.col("dist").min().over(["baseline_key", "method"])))
    speeds = sorted(d["speed_kt"].unique())
    metrics = [("d_omega_bw_rel", "∂ω_BW (rad/s)"), ("d_tau_p_rel", "∂τp (s)"), ("d_distance_rel", "∂D")]
    fig, axes = panel_grid(len(AXES) * len(metrics), len(speeds), w=4.0, h=2.4)
    for a, axis in enumerate(AXES):
        for i, (col, name) in enumerate(metrics):
            for j, v in enumerate(speeds):
                ax = axes[a * len(metrics) + i][j]
                g = d.filter((pl.col("axis") == axis) & (pl.col("speed_kt") == v))
                for (method,), gm in g.group_by(["method"], maintain_order=True):
                    gm = gm.sort("gj_scale")
                    ax.plot(gm["gj_scale"], gm[col], ms=4, label=method.replace("_", " "),
                            **METHOD_STYLE.get(method, {}))
                ax.axhline(0, color="0.6", lw=0.8)
                ax.set_title(f"{config} {axis} {v:g} kt: {name} per ΔGJ/GJ", fontsize=8)
                ax.grid(True, alpha=0.3)
                if a == len(AXES) - 1 and i == len(metrics) - 1:
                    ax.set_xlabel("GJ / GJ0")
                ax.legend(fontsize=5)  # every panel: a method may be missing in some
    return save(fig, out / f"{config}_gj_sensitivities.png")


def step_study_plot(dataset: Path, out: Path) -> list[Path]:
    """The FD step study of one dataset, one figure per configuration."""
    d = step_study.load(dataset, "GJ", 0, True, step_study.DEFAULT_POLES)
    paths = []
    for (config,), g in d.group_by(["configuration"], maintain_order=True):
        png = out / f"step_study_{config}.png"
        step_study.step_study_figure(g, png, 3.0, True, "GJ")
        print(f"wrote {png}")
        paths.append(png)
    return paths


def fan(csv: Path, png: Path) -> Path:
    """Fan plot of a `rotorsweep modes --format csv` file."""
    fan_plot.main(str(csv), str(png))
    print(f"wrote {png}")
    return png


# --------------------------------------------------------------- main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("datasets", type=Path, nargs="+")
    ap.add_argument("--out", type=Path, required=True, help="folder for the PNGs (created)")
    ap.add_argument("--fan", type=Path, action="append", default=[], help="fan CSV (repeatable)")
    ap.add_argument("--boundaries", type=Path, default=REPO / "data" / "ads33",
                    help="folder of ADS-33 boundary TOML files (default: the repository's)")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)

    steps = [d for d in a.datasets if has_table(d, "hq_sensitivities") and fd_step_count(d) > 1]
    sweeps = [d for d in a.datasets if d not in steps]
    for d in steps:
        step_study_plot(d, a.out)
    hq = load(sweeps, "hq")
    if hq is not None:
        hq = gj_only(hq)
        hs = load(sweeps, "hq_sensitivities")
        sens = semi_uniform(hs)
        poles = gj_only(load(sweeps, "poles"))
        bounds = boundaries(a.boundaries)
        for config in sorted(hq["configuration"].unique()):
            if hq.filter(pl.col("configuration") == config)["gj_scale"].n_unique() < 2:
                print(f"{config}: a single GJ value, no GJ-sweep figures")
                continue
            bandwidth_vs_gj(hq, sens, config, a.out)
            tau_p_vs_gj(hq, sens, config, a.out)
            distance_vs_gj(hq, sens, config, a.out)
            ads33_chart(hq, bounds, config, a.out)
            for speed in sorted(poles.filter(pl.col("configuration") == config)["speed_kt"].unique()):
                pole_loci(poles, config, speed, a.out)
            if hs is not None:
                gj_sensitivities(hs, config, a.out)
    for csv in a.fan:
        fan(csv, a.out / f"fan_{csv.stem}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
