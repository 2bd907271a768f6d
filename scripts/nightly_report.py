#!/usr/bin/env python3
"""The nightly report: one self-contained HTML page (figures embedded as PNG
`data:` URIs, no network needed to view it) summarising a rotorsweep dataset,
and with --against what changed since a previous one.

    python scripts/nightly_report.py out/nightly --out report.html
    python scripts/nightly_report.py out/nightly --against old/nightly --out report.html \
        [--rtol 1e-6] [--atol 1e-9] [--diff-csv changes.csv]

Sections (docs/nightly-report.md describes each and its tolerance):
- summary: baselines ok / failed (the failures with their messages), summed
  analysis time per step, spec, version, plan fingerprint and input
  fingerprints from manifest.json;
- Level maps: per configuration, axis and speed, the ADS-33 Level over the two
  most varied design dimensions (every other dimension summarised as the
  fraction of its points at Level 1 and the worst Level);
- ω_BW against τp on the Level boundaries of data/ads33, and the design points
  whose metrics are flagged fragile (column `smooth` of `hq`, when present);
- the least-damped rotor poles (ζ against ω) and the body poles (complex
  plane) over the design grid, by label (the averaged model's, when the
  dataset also has Floquet exponents);
- with `[analysis] stability = "both"`: the Floquet exponents against the
  averaged poles (real-part difference against speed for the body and first
  lag modes of the nominal design, ζ against ζ over the design grid, the
  largest differences);
- element-wise sensitivity maps (element × speed, per property) of the
  least-damped rotor mode's ζ and of each axis's ω_BW, τp and D, with the
  element's span, and a ranking of the most influential elements;
- with --against: baselines added or removed, new failures, Level changes,
  and every metric, trim value, blade frequency and pole that moved beyond
  the tolerance |new − old| > atol + rtol·max(|old|, |new|), sorted by size.

Exit status 0 on success, 2 on bad input (a missing dataset, manifest or
table). Needs polars, pyarrow and matplotlib (scripts/requirements.txt).
"""
from __future__ import annotations

import argparse
import base64
import html
import io
import json
import math
import sys
import time
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm  # noqa: E402
from PIL import Image  # noqa: E402  (Pillow: a dependency of matplotlib)

sys.path.insert(0, str(Path(__file__).parent))
from rotorsweep_dataset import has_table, table_glob  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
DPI = 80
plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "xtick.labelsize": 8,
                     "ytick.labelsize": 8, "legend.fontsize": 8})
LEVEL_COLORS = {1: "#1a9850", 2: "#fdae61", 3: "#d73027"}
HQ_METRICS = {  # column: (label, unit)
    "omega_bw_rad_s": ("ω_BW", "rad/s"),
    "omega_bw_phase_rad_s": ("ω_BW,phase", "rad/s"),
    "omega_bw_gain_rad_s": ("ω_BW,gain", "rad/s"),
    "omega_180_rad_s": ("ω_180", "rad/s"),
    "tau_p_s": ("τp", "s"),
    "distance_level1": ("D", "-"),
}
HQ_LABELS = ["limited_by", "phase_fit", "status"]
SENS_OUTPUTS = [  # (key, title, axis or None, column of hq_sensitivities / pole_sensitivities, unit)
    ("zeta", "ζ of the least-damped rotor mode", None, "d_zeta_rel", "-"),
    ("bw_pitch", "ω_BW pitch", "pitch", "d_omega_bw_rel", "rad/s"),
    ("bw_roll", "ω_BW roll", "roll", "d_omega_bw_rel", "rad/s"),
    ("tau_pitch", "τp pitch", "pitch", "d_tau_p_rel", "s"),
    ("tau_roll", "τp roll", "roll", "d_tau_p_rel", "s"),
    ("d_pitch", "D pitch", "pitch", "d_distance_rel", "-"),
    ("d_roll", "D roll", "roll", "d_distance_rel", "-"),
]
SECTIONS = [
    ("summary", "Summary"),
    ("levels", "Level maps over the design grid"),
    ("ads33", "Bandwidth and phase delay against the Level boundaries"),
    ("fragile", "Design points with fragile metrics"),
    ("poles", "Least-damped rotor poles and body poles"),
    ("floquet", "Floquet against averaged poles"),
    ("sensitivities", "Element-wise sensitivity maps"),
    ("ranking", "Most influential elements"),
    ("changes", "Changes since the previous dataset"),
]
MAX_ROWS = 200  # rows of a long table shown in the page (the count is always given)


class BadInput(Exception):
    pass


# ----------------------------------------------------------------- data


class Dataset:
    """The tables of one dataset the report needs, ok baselines only (except
    `baselines` itself)."""

    def __init__(self, folder: Path):
        self.folder = folder
        mf = folder / "manifest.json"
        if not folder.is_dir():
            raise BadInput(f"{folder}: not a dataset folder")
        if not mf.is_file():
            raise BadInput(f"{mf}: missing (not a rotorsweep dataset)")
        try:
            self.manifest = json.loads(mf.read_text())
        except json.JSONDecodeError as e:
            raise BadInput(f"{mf}: not JSON ({e})") from e
        if not has_table(folder, "baselines"):
            raise BadInput(f"{folder}/baselines: no Parquet part files")
        self.baselines = pl.read_parquet(table_glob(folder, "baselines"))
        self.ok_keys = self.baselines.filter(pl.col("status") == "ok").select("baseline_key")
        self.design_cols = [c for c in self.baselines.columns if c.endswith("_scale")]
        self.blocks = {b["block"]: b["elements"] for b in self.manifest.get("station_blocks", [])}

    def has(self, table: str) -> bool:
        return has_table(self.folder, table)

    def scan(self, table: str) -> pl.LazyFrame | None:
        if not self.has(table):
            return None
        return pl.scan_parquet(table_glob(self.folder, table)).join(
            self.ok_keys.lazy(), on="baseline_key", how="semi")

    def read(self, table: str, columns: list[str] | None = None) -> pl.DataFrame | None:
        lf = self.scan(table)
        if lf is None:
            return None
        if columns is not None:
            have = lf.collect_schema().names()
            lf = lf.select([c for c in columns if c in have])
        return lf.collect()

    def design_label(self, col: str) -> str:
        """A design column for people: `station2_gj_scale` → `GJ scale, elements 4–7`."""
        prop = {"gj": "GJ", "ei_flap": "EI_flap", "ei_lag": "EI_lag"}
        if col.startswith("station"):
            b, rest = col[len("station"):].split("_", 1)
            els = self.blocks.get(int(b), [])
            span = f"elements {els[0]}–{els[-1]}" if len(els) > 1 else f"element {els[0]}" if els else f"block {b}"
            return f"{prop.get(rest[:-len('_scale')], rest)} scale, {span}"
        return f"{prop.get(col[:-len('_scale')], col)} scale, whole blade"


def varied_dims(df: pl.DataFrame, cols: list[str]) -> list[str]:
    """Design columns that vary in df, most varied first: more distinct
    values, then the wider ratio max/min, then spec order."""
    out = []
    for i, c in enumerate(cols):
        u = df[c].unique().drop_nulls()
        if u.len() > 1:
            out.append((-u.len(), -(float(u.max()) / float(u.min())), i, c))
    return [c for *_, c in sorted(out)]


def nominal(df: pl.DataFrame, cols: list[str]) -> pl.DataFrame:
    """The row of the design closest to nominal (every scale 1; else the
    least sum of |ln scale|, ties broken by baseline_key)."""
    if df.height == 0 or not cols:
        return df.head(1)
    dist = pl.sum_horizontal([pl.col(c).log().abs() for c in cols])
    return df.with_columns(__d=dist).sort(["__d", "baseline_key"]).head(1).drop("__d")


def least_damped_rotor(poles: pl.DataFrame) -> pl.DataFrame:
    """Per baseline, the rotor pole (upper half plane) of least ζ."""
    r = poles.filter(pl.col("label").str.starts_with("rotor.") & (pl.col("imag_rad_s") >= 0))
    return r.sort(["baseline_key", "zeta", "pole"]).group_by("baseline_key", maintain_order=True).first()


def boundaries() -> list[dict]:
    out = []
    for f in sorted((REPO / "data" / "ads33").glob("*.toml")):
        doc = tomllib.loads(f.read_text())
        for b in doc.get("boundary", []):
            out.append(dict(b, verified=doc.get("verified", False)))
    return out


# ------------------------------------------------------------ html bits


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def fmt(v, digits: int = 4) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        if math.isinf(v):
            return "∞"
        return f"{v:.{digits}g}"
    return str(v)


def table_html(df: pl.DataFrame, headers: dict[str, str] | None = None, limit: int = MAX_ROWS,
               digits: int = 4, what: str = "rows") -> str:
    headers = headers or {}
    if df.height == 0:
        return "<p class='none'>none</p>"
    head = "".join(f"<th>{esc(headers.get(c, c))}</th>" for c in df.columns)
    body = []
    for row in df.head(limit).iter_rows():
        body.append("<tr>" + "".join(
            f"<td class='{'num' if isinstance(v, (int, float)) and not isinstance(v, bool) else ''}'>"
            f"{esc(fmt(v, digits))}</td>" for v in row) + "</tr>")
    note = ""
    if df.height > limit:
        note = f"<p class='note'>{limit} of {df.height} {what} shown.</p>"
    return (f"<div class='wide'><table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"
            f"{note}")


def figure_html(fig, caption: str, alt: str) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    plt.close(fig)
    # a 256-colour palette PNG: a third of the bytes of the RGBA one for these flat-coloured figures
    buf.seek(0)
    img = Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                                    dither=Image.Dither.NONE)
    out = io.BytesIO()
    img.save(out, format="PNG", optimize=True)
    data = base64.b64encode(out.getvalue()).decode("ascii")
    return (f"<figure><img alt='{esc(alt)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{esc(caption)}</figcaption></figure>")


def panels(nrows: int, ncols: int, pw: float, ph: float, left: float = 0.8, right: float = 0.3,
           bottom: float = 0.6, top: float = 0.35, wgap: float = 0.6, hgap: float = 0.8):
    """A figure of nrows × ncols axes of pw × ph inches with fixed margins and
    gaps in inches (a fixed layout: no layout engine to iterate, no overlap
    as long as the margins hold the labels). Returns fig, grid, width, and a
    function giving the figure-fraction rectangle of a box in inches."""
    w = left + ncols * pw + (ncols - 1) * wgap + right
    h = bottom + nrows * ph + (nrows - 1) * hgap + top
    fig = plt.figure(figsize=(w, h))

    def rect(x: float, y_from_top: float, bw: float, bh: float) -> list[float]:
        return [x / w, (h - y_from_top - bh) / h, bw / w, bh / h]

    grid = [[fig.add_axes(rect(left + j * (pw + wgap), top + i * (ph + hgap), pw, ph)) for j in range(ncols)]
            for i in range(nrows)]
    return fig, grid, w, rect


def no_rows(ax, title: str) -> None:
    ax.set_axis_off()
    ax.set_title(title)
    ax.text(0.5, 0.5, "no ok rows", ha="center", va="center", transform=ax.transAxes, color="r")


def speed_title(v: float) -> str:
    return f"{v:g} kt"


# ----------------------------------------------------------- sections


def summary_section(ds: Dataset, elapsed_note: str) -> str:
    m = ds.manifest
    b = ds.baselines
    counts = m.get("counts", {})
    n_ok = b.filter(pl.col("status") == "ok").height
    failed = b.filter(pl.col("status") != "ok")
    parts = ["<table class='kv'>"]
    kv = [
        ("dataset", m.get("name", ds.folder.name)),
        ("rotorsweep version", m.get("rotorsweep_version")),
        ("plan fingerprint", m.get("plan_fingerprint")),
        ("spec file", m.get("spec_file")),
        ("baselines planned / complete", f"{counts.get('baselines_planned', '?')} / {b.height}"),
        ("ok / failed", f"{n_ok} / {failed.height}"),
    ]
    for role in m.get("inputs", []):
        kv.append((f"input: {role.get('role')}", f"{role.get('file')} — {role.get('fingerprint')}"))
    tcols = [c for c in b.columns if c.startswith("t_") and c.endswith("_s")]
    if tcols:
        sums = b.select([pl.col(c).sum() for c in tcols]).row(0)
        total = sum(s for s in sums if s is not None)
        per = ", ".join(f"{c[2:-2]} {s:.1f} s" for c, s in zip(tcols, sums) if s is not None)
        kv.append(("analysis time, summed over baselines", f"{total:.1f} s ({per}); "
                   "wall time is not recorded in the dataset"))
    kv.append(("report", elapsed_note))
    for k, v in kv:
        parts.append(f"<tr><th>{esc(k)}</th><td>{esc(fmt(v))}</td></tr>")
    parts.append("</table>")
    parts.append(f"<h3>Failed baselines ({failed.height})</h3>")
    if failed.height:
        grouped = (failed.group_by("configuration", "speed_kt", "status", "message")
                   .agg(pl.len().alias("baselines"), pl.col("baseline_key").first().alias("first baseline_key"))
                   .sort(["baselines", "configuration", "speed_kt"], descending=[True, False, False]))
        parts.append("<p>Grouped by configuration, speed, status and message.</p>")
        parts.append(table_html(grouped, what="groups"))
    else:
        parts.append("<p class='none'>none: every baseline is ok</p>")
    parts.append(f"<details><summary>spec ({esc(m.get('spec_file', ''))})</summary>"
                 f"<pre>{esc(m.get('spec_text', ''))}</pre></details>")
    return "".join(parts)


def level_maps(ds: Dataset, hq: pl.DataFrame) -> str:
    out = []
    cmap = ListedColormap(["#bdbdbd", LEVEL_COLORS[1], LEVEL_COLORS[2], LEVEL_COLORS[3]])
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], cmap.N)
    for config in sorted(hq["configuration"].unique()):
        d = hq.filter(pl.col("configuration") == config)
        dims = varied_dims(d, ds.design_cols)
        xdim, ydim = (dims + [None, None])[:2]
        others = dims[2:]
        axes_ = sorted(d["axis"].unique())
        speeds = sorted(d["speed_kt"].unique())
        pw = min(2.4, 9.6 / len(speeds))
        fig, grid, _w, rect = panels(len(axes_), len(speeds), pw, 2.2, left=0.9, right=1.9, bottom=0.55, top=0.3,
                                     wgap=0.55, hgap=0.75)
        im = None
        keys = [c for c in (xdim, ydim) if c]
        for i, axis in enumerate(axes_):
            for j, v in enumerate(speeds):
                ax = grid[i][j]
                g = d.filter((pl.col("axis") == axis) & (pl.col("speed_kt") == v))
                if g.height == 0:
                    no_rows(ax, f"{config} {axis}, {speed_title(v)}")
                    continue
                stats = [(pl.col("level") == 1).fill_null(False).mean().alias("frac"),
                         pl.col("level").max().alias("worst"), pl.col("level").null_count().alias("missing")]
                agg = g.group_by(keys).agg(stats) if keys else g.select(stats)
                xs = sorted(g[xdim].unique()) if xdim else [1.0]
                ys = sorted(g[ydim].unique()) if ydim else [1.0]
                z = np.zeros((len(ys), len(xs)))
                text = {}
                for row in agg.iter_rows(named=True):
                    xi = xs.index(row[xdim]) if xdim else 0
                    yi = ys.index(row[ydim]) if ydim else 0
                    z[yi, xi] = row["worst"] if row["worst"] is not None and row["missing"] == 0 else 0
                    if row["frac"] not in (0.0, 1.0):
                        text[(yi, xi)] = f"{row['frac']:.0%} L1"
                im = ax.imshow(z, origin="lower", cmap=cmap, norm=norm, aspect="auto")
                if len(xs) * len(ys) <= 64:
                    for (yi, xi), t in text.items():
                        ax.text(xi, yi, t, ha="center", va="center", fontsize=8)
                ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
                ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
                ax.set_xlabel(ds.design_label(xdim) if xdim else "(no design dimension varies)", fontsize=8)
                if j == 0:
                    ax.set_ylabel(ds.design_label(ydim) if ydim else "", fontsize=8)
                ax.set_title(f"{config} {axis}, {speed_title(v)}")
        if im is not None:
            x0 = 0.9 + len(speeds) * pw + (len(speeds) - 1) * 0.55 + 0.3
            cb = fig.colorbar(im, cax=fig.add_axes(rect(x0, 0.3, 0.18, 2.2 * len(axes_) + 0.75 * (len(axes_) - 1))),
                              ticks=[0, 1, 2, 3])
            cb.ax.set_yticklabels(["missing", "Level 1", "Level 2", "Level 3"])
            cb.set_label("worst Level over the other design dimensions")
        summarised = ", ".join(ds.design_label(c) for c in others) or "none"
        caption = (f"{config}: ADS-33 Level ({d['mte'][0]}) over {ds.design_label(xdim) if xdim else 'one design'}"
                   f"{' × ' + ds.design_label(ydim) if ydim else ''}, one panel per axis and speed. Colour: the "
                   f"worst Level among the design points of the cell (the other dimensions: {summarised}; grey "
                   "where a metric is missing); text, where the cell is mixed: the fraction of its points at "
                   "Level 1. Boundaries are the shipped, unverified ones.")
        out.append(figure_html(fig, caption, f"Level map {config}"))
    return "".join(out)


def draw_boundary(ax, b: dict, xmax: float, labelled: set) -> None:
    xs = [p["omega"] for p in b["points"]]
    ys = [p["tau_p"] for p in b["points"]]
    if xs[-1] < xmax:
        xs.append(xmax)
        ys.append(ys[-1])
    lab = f"Level {b['level']}/{b['level'] + 1} boundary"
    style = dict(color="k", lw=1.4) if b["level"] == 1 else dict(color="0.45", lw=1.1, ls="--")
    ax.plot(xs, ys, **style, label=None if lab in labelled else lab)
    labelled.add(lab)


def ads33_section(ds: Dataset, hq: pl.DataFrame, bounds: list[dict]) -> str:
    out = []
    smooth = "smooth" in hq.columns
    for config in sorted(hq["configuration"].unique()):
        d = hq.filter(pl.col("configuration") == config)
        axes_ = sorted(d["axis"].unique())
        speeds = sorted(d["speed_kt"].unique())
        pw = min(2.45, 9.8 / len(speeds))
        width = 0.8 + len(speeds) * pw + (len(speeds) - 1) * 0.8 + 0.3
        ncol = max(1, min(7, int(width / 1.9)))
        legend_rows = -(-7 // ncol)
        fig, grid, width, rect = panels(len(axes_), len(speeds), pw, 2.3, left=0.8, right=0.3,
                                        bottom=0.6 + 0.22 * legend_rows, top=0.3, wgap=0.8, hgap=0.8)
        handles = {}
        for i, axis in enumerate(axes_):
            for j, v in enumerate(speeds):
                ax = grid[i][j]
                g = d.filter((pl.col("axis") == axis) & (pl.col("speed_kt") == v))
                if g.height == 0:
                    no_rows(ax, f"{config} {axis}, {speed_title(v)}")
                    continue
                gv = g.filter(pl.col("omega_bw_rad_s").is_not_null() & pl.col("tau_p_s").is_not_null())
                regime, mte = g["regime"][0], g["mte"][0]
                xmax = max(6.0, float(gv["omega_bw_rad_s"].max() or 0) * 1.1)
                labelled: set = set()
                for b in bounds:
                    if (b["axis"], b["regime"], b["mte"]) == (axis, regime, mte):
                        draw_boundary(ax, b, xmax, labelled)
                for lev in (1, 2, 3):
                    s = gv.filter(pl.col("level") == lev)
                    if s.height:
                        ax.scatter(s["omega_bw_rad_s"], s["tau_p_s"], s=14, color=LEVEL_COLORS[lev],
                                   edgecolor="k", lw=0.3, label=f"Level {lev}", zorder=3)
                nom = nominal(gv, ds.design_cols)
                if nom.height:
                    ax.scatter(nom["omega_bw_rad_s"], nom["tau_p_s"], s=90, facecolor="none", edgecolor="b",
                               lw=1.2, label="design closest to nominal", zorder=4)
                if smooth:
                    f = gv.filter(pl.col("smooth") == False)  # noqa: E712
                    if f.height:
                        ax.scatter(f["omega_bw_rad_s"], f["tau_p_s"], marker="x", s=30, color="k",
                                   label="fragile (smooth = false)", zorder=5)
                missing = g.height - gv.height
                if missing:
                    ax.text(0.02, 0.97, f"{missing} point(s) without ω_BW or τp", transform=ax.transAxes,
                            fontsize=6, va="top", color="r")
                ax.set_xlim(0, xmax)
                if gv.height:
                    lo, hi = float(gv["tau_p_s"].min()), float(gv["tau_p_s"].max())
                    ax.set_ylim(min(0.0, lo * 1.15), max(0.3, hi * 1.15))
                ax.set_xlabel("bandwidth ω_BW (rad/s)")
                ax.set_ylabel("phase delay τp (s)")
                ax.set_title(f"{config} {axis}, {speed_title(v)} ({regime})", fontsize=8.5)
                ax.grid(True, alpha=0.3)
                for h, lab in zip(*ax.get_legend_handles_labels()):
                    handles.setdefault(lab, h)
        order = ["Level 1/2 boundary", "Level 2/3 boundary", "Level 1", "Level 2", "Level 3", "design closest to nominal",
                 "fragile (smooth = false)"]
        labs = [lab for lab in order if lab in handles]
        fig.legend([handles[lab] for lab in labs], labs, loc="lower center", ncol=min(len(labs), ncol),
                   frameon=False, bbox_to_anchor=(0.5, 0.0))
        caption = (f"{config}: bandwidth ω_BW against phase delay τp of every design point, coloured by its "
                   "Level, on the Level 1/2 and 2/3 boundaries of data/ads33 for the axis, regime and MTE "
                   "(unverified recollections, illustrative only); the blue ring is the design closest to nominal (every scale 1)"
                   + ("; crosses mark metrics flagged fragile." if smooth else "."))
        out.append(figure_html(fig, caption, f"ADS-33 chart {config}"))
    return "".join(out)


def fragile_section(hq: pl.DataFrame, hs: pl.DataFrame | None, top: int = 40) -> str:
    if "smooth" not in hq.columns:
        return "<p class='none'>fragility flags not in this dataset (no column <code>smooth</code> in <code>hq</code>)</p>"
    f = hq.filter(pl.col("smooth") == False)  # noqa: E712
    margins = "switch_margin_rel" in hq.columns
    parts = [f"<p>{f.height} of {hq.height} hq rows have <code>smooth = false</code> "
             + ("(a switch of a metric lies within the sweep's own step, to first order from the sensitivities: "
                "the metric can jump between this design and its neighbour).</p>" if margins else
                "(the metric sits near a switch or branch change, so small design changes can move it by a step).</p>")]
    cols = ["configuration", "speed_kt", "axis", "baseline_key", "omega_bw_rad_s", "tau_p_s", "distance_level1",
            "level", "limited_by", "phase_fit"]
    if margins:
        # nearest switch first: the smallest relative change along a design scale of the sweep that reaches it
        cols += ["switch_margin_design_rel", "switch_margin_design", "switch_margin_rel", "switch_margin_switch",
                 "switch_margin_parameter", "switch_margin_element"]
        key = pl.coalesce(pl.col("switch_margin_design_rel"), pl.col("switch_margin_rel")).abs()
        f = f.with_columns(_key=key).sort("_key", nulls_last=True)
        n = f.height
        if n > top:
            parts.append(f"<p>The {top} nearest switches (smallest |switch_margin_design_rel|, the relative change "
                         f"of a design scale that reaches the switch); {n - top} more rows are not listed.</p>")
        f = f.head(top)
    else:
        f = f.sort(["configuration", "speed_kt", "axis"])
    parts.append(table_html(f.select([c for c in cols if c in f.columns])))
    if hs is not None and "smooth" in hs.columns:
        n = hs.filter(pl.col("smooth") == False).height  # noqa: E712
        parts.append(f"<p>{n} of {hs.height} semi-analytical hq_sensitivities rows have <code>smooth = false</code>; "
                     "they are left out of the sensitivity maps and the ranking.</p>")
    return "".join(parts)


def poles_section(ds: Dataset, poles: pl.DataFrame) -> str:
    out = []
    ld = least_damped_rotor(poles)
    rows = []
    for config in sorted(poles["configuration"].unique()):
        p = poles.filter((pl.col("configuration") == config) & (pl.col("imag_rad_s") >= 0))
        speeds = sorted(p["speed_kt"].unique())
        fig, grid, _w, _rect = panels(len(speeds), 2, 4.2, 2.3, left=0.8, right=2.2, bottom=0.55, top=0.3,
                                      wgap=2.4, hgap=0.8)
        for i, v in enumerate(speeds):
            pv = p.filter(pl.col("speed_kt") == v)
            keys = ld.filter((pl.col("configuration") == config) & (pl.col("speed_kt") == v))
            counts = keys.group_by("label").len().sort(["len", "label"], descending=[True, False])
            labels = counts["label"].to_list()[:4]
            median = (pv.filter(pl.col("label").str.starts_with("rotor.")).group_by("label")
                      .agg(pl.col("zeta").median()).sort(["zeta", "label"]))
            for lab in median["label"]:
                if len(labels) >= 3:
                    break
                if lab not in labels:
                    labels.append(lab)
            ax = grid[i][0]
            for k, lab in enumerate(labels):
                s = pv.filter(pl.col("label") == lab)
                ax.scatter(s["omega_rad_s"], s["zeta"], s=10, color=f"C{k}", label=lab, alpha=0.8)
                nz = counts.filter(pl.col("label") == lab)
                rows.append(dict(configuration=config, speed_kt=v, kind="rotor", label=lab,
                                 least_damped_at=int(nz["len"][0]) if nz.height else 0, designs=s.height,
                                 zeta_min=s["zeta"].min(), zeta_max=s["zeta"].max(),
                                 omega_min=s["omega_rad_s"].min(), omega_max=s["omega_rad_s"].max()))
            ax.axhline(0, color="0.5", lw=0.8)
            ax.set_xlabel("natural frequency ω (rad/s)")
            ax.set_ylabel("damping ratio ζ (-)")
            ax.set_title(f"{config} {speed_title(v)}: least-damped rotor modes")
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
            ax.grid(True, alpha=0.3)
            ax = grid[i][1]
            body = pv.filter(pl.col("label").str.starts_with("body."))
            blabels = sorted(body["label"].unique())
            for k, lab in enumerate(blabels):
                s = body.filter(pl.col("label") == lab)
                ax.scatter(s["real_rad_s"], s["imag_rad_s"], s=10, color=f"C{k % 10}",
                           marker="os^Dv"[k // 10 % 5], label=lab, alpha=0.8)
                rows.append(dict(configuration=config, speed_kt=v, kind="body", label=lab, least_damped_at=None,
                                 designs=s.height, zeta_min=s["zeta"].min(), zeta_max=s["zeta"].max(),
                                 omega_min=s["omega_rad_s"].min(), omega_max=s["omega_rad_s"].max()))
            ax.axvline(0, color="0.5", lw=0.8)
            ax.set_xlabel("Re λ (rad/s)")
            ax.set_ylabel("Im λ (rad/s)")
            ax.set_title(f"{config} {speed_title(v)}: body poles (Im ≥ 0)")
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
            ax.grid(True, alpha=0.3)
        caption = (f"{config}: left, damping ratio against frequency of the rotor modes that are the least damped "
                   "at some design point (at least three, by label; one dot per design point); right, the body "
                   "poles in the complex plane (upper half), by label. Spread within a colour is the motion "
                   "over the design grid; right of the grey line is unstable.")
        out.append(figure_html(fig, caption, f"poles {config}"))
    t = pl.DataFrame(rows)
    out.append("<p>The same modes as numbers: range of ζ and ω over the design grid; "
               "<em>least damped at</em> counts the design points where that rotor mode is the least damped.</p>")
    out.append(table_html(t, headers=dict(least_damped_at="least damped at", zeta_min="ζ min", zeta_max="ζ max",
                                          omega_min="ω min (rad/s)", omega_max="ω max (rad/s)",
                                          speed_kt="speed (kt)")))
    return "".join(out)


def floquet_section(ds: Dataset, averaged: pl.DataFrame, floquet: pl.DataFrame) -> str:
    """Floquet exponents against the averaged poles of the same baselines, matched
    by label (the exponents carry the averaged poles' labels, docs/model.md §5.4)."""
    if floquet.height == 0:
        return ("<p class='none'>no Floquet exponents in this dataset (the spec's [analysis] stability is "
                "averaged)</p>")
    if averaged.height == 0:
        return ("<p class='none'>Floquet exponents only ([analysis] stability = \"floquet\"): nothing to compare "
                "them with; the other sections show them</p>")
    on = ["baseline_key", "label"]
    up = lambda p: p.filter(pl.col("imag_rad_s") >= 0)  # noqa: E731
    j = up(averaged).join(up(floquet).select(*on, "real_rad_s", "imag_rad_s", "zeta", "omega_rad_s"), on=on,
                          suffix="_f").with_columns(d_real=pl.col("real_rad_s_f") - pl.col("real_rad_s"))
    out = []
    nom = nominal_rows(j, ds.design_cols)
    for config in sorted(j["configuration"].unique()):
        c = nom.filter((pl.col("configuration") == config) & (pl.col("omega_rad_s") > 1e-6)
                       & (pl.col("label").str.starts_with("body.") | pl.col("label").str.starts_with("rotor.lag1.")))
        fig, grid, _w, _rect = panels(1, 2, 4.2, 2.6, left=0.8, right=2.2, bottom=0.55, top=0.3, wgap=2.4)
        ax = grid[0][0]
        for k, lab in enumerate(sorted(c["label"].unique())):
            s = c.filter(pl.col("label") == lab).sort("speed_kt")
            ax.plot(s["speed_kt"], s["d_real"], marker="os^Dv"[k // 10 % 5], ms=3, color=f"C{k % 10}", label=lab)
        ax.axhline(0, color="0.5", lw=0.8)
        ax.set_xlabel("speed (kt)")
        ax.set_ylabel("Re λ Floquet − averaged (rad/s)")
        ax.set_title(f"{config}: body and first lag modes, nominal design")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
        ax.grid(True, alpha=0.3)
        ax = grid[0][1]
        a = j.filter((pl.col("configuration") == config) & (pl.col("omega_rad_s") > 1e-6))
        sc = ax.scatter(a["zeta"], a["zeta_f"], c=a["speed_kt"], s=8, cmap="viridis")
        lo, hi = float(min(a["zeta"].min(), a["zeta_f"].min())), float(max(a["zeta"].max(), a["zeta_f"].max()))
        ax.plot([lo, hi], [lo, hi], color="0.5", lw=0.8)
        ax.set_xlabel("ζ averaged (-)")
        ax.set_ylabel("ζ Floquet (-)")
        ax.set_title(f"{config}: every mode and design point")
        fig.colorbar(sc, ax=ax, label="speed (kt)")
        ax.grid(True, alpha=0.3)
        caption = (f"{config}: left, the real-part difference Floquet − averaged of the body and first lag modes "
                   "of the design closest to nominal against speed (positive: less damped in the periodic "
                   "model); right, damping ratio of every mode (upper half plane) in the two models at every "
                   "design point, coloured by speed; on the grey line they agree.")
        out.append(figure_html(fig, caption, f"floquet {config}"))
    worst = (j.with_columns(abs_d=pl.col("d_real").abs()).sort("abs_d", descending=True)
             .group_by("configuration", "speed_kt", maintain_order=True).first()
             .sort("configuration", "speed_kt")
             .select("configuration", "speed_kt", "label", "baseline_key", pl.col("real_rad_s").alias("averaged"),
                     pl.col("real_rad_s_f").alias("floquet"), "d_real"))
    out.append("<p>Per configuration and speed, the mode and design point with the largest |Re λ| difference "
               "between the two models (rad/s).</p>")
    out.append(table_html(worst, headers=dict(speed_kt="speed (kt)", averaged="Re λ averaged",
                                              floquet="Re λ Floquet", d_real="difference")))
    return "".join(out)


def nominal_rows(df: pl.DataFrame, cols: list[str]) -> pl.DataFrame:
    """The rows of the design closest to nominal per configuration and speed (as
    `nominal`, which picks one row of a frame)."""
    if not cols:
        return df
    dist = pl.sum_horizontal([pl.col(c).log().abs() for c in cols])
    d = df.with_columns(__d=dist)
    best = d.group_by("configuration", "speed_kt").agg(pl.col("__d").min().alias("__m"),
                                                       pl.col("baseline_key").filter(pl.col("__d") == pl.col("__d").min())
                                                       .min().alias("__k"))
    return d.join(best, on=["configuration", "speed_kt"]).filter(pl.col("baseline_key") == pl.col("__k")).drop(
        "__d", "__m", "__k")


def sensitivity_data(ds: Dataset, poles: pl.DataFrame) -> tuple[pl.DataFrame, int]:
    """Long table (configuration, speed_kt, output, parameter, element, r0, r1,
    median, n) of semi-analytical p·∂y/∂p medians over the design grid, and
    the number of rows left out as not smooth."""
    frames = []
    dropped = 0
    ld = least_damped_rotor(poles).select("baseline_key", "pole")
    lf = ds.scan("pole_sensitivities")
    if lf is not None:
        if "stability" in lf.collect_schema().names():
            lf = lf.filter(pl.col("stability") == "averaged")
        ps = (lf.filter((pl.col("method") == "semi_analytical") & (pl.col("element") > 0))
              .select("baseline_key", "configuration", "speed_kt", "pole", "parameter", "element",
                      "element_r_start", "element_r_end", "d_zeta_rel")
              .join(ld.lazy(), on=["baseline_key", "pole"], how="semi")
              .rename({"d_zeta_rel": "value"}).with_columns(output=pl.lit("zeta")).drop("pole", "baseline_key"))
        frames.append(ps.collect())
    lf = ds.scan("hq_sensitivities")
    if lf is not None:
        have = lf.collect_schema().names()
        hs = lf.filter((pl.col("method") == "semi_analytical") & (pl.col("element") > 0))
        if "smooth" in have:
            dropped = hs.filter(pl.col("smooth") == False).select(pl.len()).collect().item()  # noqa: E712
            hs = hs.filter(pl.col("smooth") != False)  # noqa: E712
        hs = hs.collect()
        for key, _title, axis, col, _unit in SENS_OUTPUTS:
            if axis is None:
                continue
            frames.append(hs.filter(pl.col("axis") == axis).select(
                "configuration", "speed_kt", "parameter", "element", "element_r_start", "element_r_end",
                pl.col(col).alias("value"), pl.lit(key).alias("output")))
    if not frames:
        return pl.DataFrame(), dropped
    long = pl.concat(frames, how="vertical_relaxed")
    agg = (long.group_by("configuration", "speed_kt", "output", "parameter", "element")
           .agg(pl.col("element_r_start").first().alias("r0"), pl.col("element_r_end").first().alias("r1"),
                pl.col("value").median().alias("median"), pl.col("value").is_not_null().sum().alias("n")))
    return agg, dropped


def sensitivity_section(agg: pl.DataFrame, dropped: int) -> str:
    if agg.height == 0:
        return "<p class='none'>no element-wise sensitivities in this dataset</p>"
    out = []
    params = [p for p in ("GJ", "EI_flap", "EI_lag") if p in agg["parameter"].unique().to_list()]
    for config in sorted(agg["configuration"].unique()):
        a = agg.filter(pl.col("configuration") == config)
        outputs = [o for o in SENS_OUTPUTS if o[0] in a["output"].unique().to_list()]
        speeds = sorted(a["speed_kt"].unique())
        elems = a.select("element", "r0", "r1").unique("element").sort("element")
        fig, grid, _w, rect = panels(len(outputs), len(params), 2.6, 1.45, left=1.35, right=1.4, bottom=0.55,
                                     top=0.3, wgap=0.25, hgap=0.5)
        for i, (key, title, _axis, _col, unit) in enumerate(outputs):
            o = a.filter(pl.col("output") == key)
            vmax = float(o["median"].abs().max() or 0.0) or 1.0
            im = None
            for j, par in enumerate(params):
                ax = grid[i][j]
                z = np.full((elems.height, len(speeds)), np.nan)
                for row in o.filter(pl.col("parameter") == par).iter_rows(named=True):
                    if row["median"] is not None:
                        z[elems["element"].to_list().index(row["element"]), speeds.index(row["speed_kt"])] = row["median"]
                im = ax.imshow(z, origin="lower", cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -vmax, vmax), aspect="auto")
                ax.set_xticks(range(len(speeds)), [f"{v:g}" for v in speeds])
                ys = list(range(elems.height))
                step = max(1, elems.height // 10)
                ax.set_yticks(ys[::step], [f"{e} ({r0:.2f}–{r1:.2f})" for e, r0, r1 in elems.rows()][::step]
                              if j == 0 else [], fontsize=7)
                ax.set_title(f"{title}: {par}")
                if i == len(outputs) - 1:
                    ax.set_xlabel("speed (kt)")
                if j == 0:
                    ax.set_ylabel("element (r/R span)", fontsize=8)
            x0 = 1.35 + len(params) * 2.6 + (len(params) - 1) * 0.25 + 0.15
            cb = fig.colorbar(im, cax=fig.add_axes(rect(x0, 0.3 + i * (1.45 + 0.5), 0.15, 1.45)))
            cb.set_label(f"p·∂y/∂p ({unit})", fontsize=8)
            cb.ax.tick_params(labelsize=7)
        caption = (f"{config}: semi-analytical change of each output per unit relative change of one element's "
                   "property (p·∂y/∂p), median over the design grid, element (root at the bottom, its r/R span in "
                   "brackets) against speed; one row per output, with its own symmetric colour scale (red raises "
                   "the output, blue lowers it).")
        out.append(figure_html(fig, caption, f"sensitivity maps {config}"))
    if dropped:
        out.append(f"<p>{dropped} hq_sensitivities rows flagged <code>smooth = false</code> are left out.</p>")
    return "".join(out)


def ranking_section(agg: pl.DataFrame, top: int = 3) -> str:
    if agg.height == 0:
        return "<p class='none'>no element-wise sensitivities in this dataset</p>"
    titles = {k: (t, u) for k, t, _a, _c, u in SENS_OUTPUTS}
    a = agg.filter(pl.col("median").is_not_null()).with_columns(mag=pl.col("median").abs())
    best = (a.sort("mag", descending=True)
            .group_by("configuration", "output", "parameter", "element", maintain_order=True).first())
    ranked = (best.sort("mag", descending=True).group_by("configuration", "output", maintain_order=True)
              .head(top).with_columns(rank=pl.col("mag").rank("ordinal", descending=True)
                                      .over("configuration", "output").cast(pl.Int64)))
    order = {k: i for i, (k, *_rest) in enumerate(SENS_OUTPUTS)}
    ranked = ranked.with_columns(o=pl.col("output").replace_strict(order, return_dtype=pl.Int64)).sort(
        ["configuration", "o", "rank"])
    t = ranked.select(
        "configuration",
        pl.col("output").replace_strict({k: v[0] for k, v in titles.items()}).alias("output"),
        "rank", "parameter", "element",
        pl.format("{}–{}", pl.col("r0").round(3), pl.col("r1").round(3)).alias("span r/R"),
        pl.col("median").alias("p·∂y/∂p (median over designs)"),
        pl.col("output").replace_strict({k: v[1] for k, v in titles.items()}).alias("unit"),
        pl.col("speed_kt").alias("at speed (kt)"))
    return (f"<p>Per configuration and output, the {top} (property, element) pairs with the largest |median "
            "p·∂y/∂p| at any speed (the number is signed, at that speed).</p>" + table_html(t))


# -------------------------------------------------------------- diff


def _changes(new: pl.DataFrame, old: pl.DataFrame, on: list[str], item: str | None, table: str,
             floats: list[str], labels: list[str], rtol: float, atol: float) -> pl.DataFrame:
    """Rows (table, configuration, speed_kt, baseline_key, item, quantity,
    old, new, delta, relative) of every value that moved."""
    cols = ["configuration", "speed_kt"]
    j = new.select(on + cols + floats + labels).join(old.select(on + floats + labels), on=on, how="inner",
                                                     suffix="__old")
    frames = []
    itm = pl.col(item).cast(pl.String) if item else pl.lit("")
    for c in floats:
        n, o = pl.col(c), pl.col(c + "__old")
        d = (n - o).abs()
        scale = pl.max_horizontal(n.abs(), o.abs())
        moved = (n.is_null() != o.is_null()) | (d > atol + rtol * scale)
        frames.append(j.filter(moved).select(
            pl.lit(table).alias("table"), *cols, "baseline_key", itm.alias("item"), pl.lit(c).alias("quantity"),
            o.round_sig_figs(8).cast(pl.String).alias("old"), n.round_sig_figs(8).cast(pl.String).alias("new"),
            (n - o).alias("delta"),
            pl.when(n.is_null() | o.is_null()).then(float("inf")).otherwise(d / scale).alias("relative")))
    for c in labels:
        n, o = pl.col(c).cast(pl.String), pl.col(c + "__old").cast(pl.String)
        moved = n.ne_missing(o)
        frames.append(j.filter(moved).select(
            pl.lit(table).alias("table"), *cols, "baseline_key", itm.alias("item"), pl.lit(c).alias("quantity"),
            o.alias("old"), n.alias("new"), pl.lit(None, dtype=pl.Float64).alias("delta"),
            pl.lit(float("inf")).alias("relative")))
    return pl.concat(frames) if frames else pl.DataFrame()


def floquet_named(p: pl.DataFrame) -> pl.DataFrame:
    """Floquet rows (`stability = floquet`) with ` (floquet)` appended to their label,
    so that an exponent and the averaged pole of the same label are two items."""
    if "stability" not in p.columns:
        return p
    return p.with_columns(label=pl.when(pl.col("stability") == "floquet")
                          .then(pl.format("{} (floquet)", "label")).otherwise("label")).drop("stability")


def pole_items(p: pl.DataFrame) -> pl.DataFrame:
    """Poles of the upper half plane (a complex pair is one item), one per
    (baseline_key, label): a label held by several such poles gets ` [k]`
    appended, k by descending Im λ, then ascending Re λ."""
    p = p.filter(pl.col("imag_rad_s") >= 0).sort(["baseline_key", "label", "imag_rad_s", "real_rad_s"],
                                                 descending=[False, False, True, False])
    k = pl.col("pole").cum_count().over(["baseline_key", "label"])
    return p.with_columns(label=pl.when(k > 1).then(pl.format("{} [{}]", "label", k)).otherwise("label"))


def diff_data(new: Dataset, old: Dataset, rtol: float, atol: float) -> dict:
    bn, bo = new.baselines, old.baselines
    key_cols = ["baseline_key", "configuration", "speed_kt", "status", "message"]
    added = bn.join(bo, on="baseline_key", how="anti").select(key_cols)
    removed = bo.join(bn, on="baseline_key", how="anti").select(key_cols)
    both = bn.select(key_cols).join(bo.select("baseline_key", "status", "message"), on="baseline_key",
                                    suffix="_old")
    new_fail = pl.concat([
        both.filter((pl.col("status") != "ok") & (pl.col("status_old") == "ok")).select(key_cols)
        .with_columns(pl.lit("was ok").alias("before")),
        added.filter(pl.col("status") != "ok").with_columns(pl.lit("new baseline").alias("before")),
    ])
    fixed = both.filter((pl.col("status") == "ok") & (pl.col("status_old") != "ok")).select(
        "baseline_key", "configuration", "speed_kt", "status_old", "message_old")
    changes = []
    level = pl.DataFrame()
    ok_both = both.filter((pl.col("status") == "ok") & (pl.col("status_old") == "ok")).select("baseline_key")

    def pair(table):
        a, b = new.read(table), old.read(table)
        if a is None or b is None:
            return None, None
        a = a.join(ok_both, on="baseline_key", how="semi")
        b = b.join(ok_both, on="baseline_key", how="semi")
        return a, b

    a, b = pair("hq")
    if a is not None:
        floats = [c for c in HQ_METRICS if c in a.columns and c in b.columns]
        labels = [c for c in HQ_LABELS + ["smooth"] if c in a.columns and c in b.columns]
        changes.append(_changes(a, b, ["baseline_key", "axis"], "axis", "hq", floats, labels, rtol, atol))
        lj = a.join(b.select("baseline_key", "axis", "level"), on=["baseline_key", "axis"], suffix="_old")
        level = lj.filter(pl.col("level").ne_missing(pl.col("level_old"))).select(
            "configuration", "speed_kt", "axis", "baseline_key", pl.col("level_old").alias("old Level"),
            pl.col("level").alias("new Level"), "distance_level1").sort(["configuration", "speed_kt", "axis"])
    a, b = pair("poles")
    if a is not None:
        # a Floquet exponent is its own item beside the averaged pole of its label
        a, b = pole_items(floquet_named(a)), pole_items(floquet_named(b))
        changes.append(_changes(a, b, ["baseline_key", "label"], "label", "poles",
                                ["real_rad_s", "imag_rad_s"], [], rtol, atol))
        for x, y, what in ((a, b, "pole label added"), (b, a, "pole label removed")):
            only = x.join(y, on=["baseline_key", "label"], how="anti")
            if only.height:
                changes.append(only.select(
                    pl.lit("poles").alias("table"), "configuration", "speed_kt", "baseline_key",
                    pl.col("label").alias("item"), pl.lit(what).alias("quantity"),
                    pl.lit(None, dtype=pl.String).alias("old") if what.endswith("added") else pl.format(
                        "{}{:+}j", "real_rad_s", "imag_rad_s").alias("old"),
                    pl.format("{}{:+}j", "real_rad_s", "imag_rad_s").alias("new") if what.endswith("added")
                    else pl.lit(None, dtype=pl.String).alias("new"),
                    pl.lit(None, dtype=pl.Float64).alias("delta"), pl.lit(float("inf")).alias("relative")))
    a, b = pair("trim")
    if a is not None:
        floats = [c for c, t in a.schema.items() if t == pl.Float64 and c not in new.design_cols
                  and c != "speed_kt" and c in b.columns]
        changes.append(_changes(a, b, ["baseline_key"], None, "trim", floats, [], rtol, atol))
    a, b = pair("modes")
    if a is not None:
        changes.append(_changes(a, b, ["baseline_key", "mode"], "mode", "modes", ["frequency_per_rev"], ["kind"],
                                rtol, atol))
    a, b = pair("hq_sensitivities")
    if a is not None:
        k = ["baseline_key", "axis", "parameter", "element", "method", "step"]
        item = pl.format("{} {} e{} {}", "axis", "parameter", "element", "method") + pl.when(
            pl.col("step").is_not_null()).then(pl.format(" step {}", "step")).otherwise(pl.lit(""))
        a = a.with_columns(item=item).with_columns(pl.col("step").fill_null(0.0))
        b = b.with_columns(item=item).with_columns(pl.col("step").fill_null(0.0))
        floats = [c for c in ("d_omega_bw_rel", "d_tau_p_rel", "d_distance_rel") if c in a.columns]
        changes.append(_changes(a, b, k + ["item"], "item", "hq_sensitivities", floats, [], rtol, atol))
    changes = [c for c in changes if c.height]
    ch = pl.concat(changes, how="vertical_relaxed") if changes else pl.DataFrame(schema={
        "table": pl.String, "configuration": pl.String, "speed_kt": pl.Float64, "baseline_key": pl.String,
        "item": pl.String, "quantity": pl.String, "old": pl.String, "new": pl.String, "delta": pl.Float64,
        "relative": pl.Float64})
    ch = ch.sort(["relative", "table", "baseline_key", "item", "quantity"], descending=[True, False, False, False,
                                                                                          False], nulls_last=True)
    return dict(added=added, removed=removed, new_fail=new_fail, fixed=fixed, level=level, changes=ch)


def changes_section(new: Dataset, old: Dataset, d: dict, rtol: float, atol: float) -> str:
    mn, mo = new.manifest, old.manifest
    rows = [("dataset folder", str(old.folder), str(new.folder)),
            ("rotorsweep version", mo.get("rotorsweep_version"), mn.get("rotorsweep_version")),
            ("plan fingerprint", mo.get("plan_fingerprint"), mn.get("plan_fingerprint"))]
    io_ = {i["role"]: f"{i['file']} — {i['fingerprint']}" for i in mo.get("inputs", [])}
    in_ = {i["role"]: f"{i['file']} — {i['fingerprint']}" for i in mn.get("inputs", [])}
    for role in sorted(set(io_) | set(in_)):
        rows.append((f"input: {role}", io_.get(role), in_.get(role)))
    rows.append(("spec text", "(same)" if mo.get("spec_text") == mn.get("spec_text") else "differs", ""))
    t = "".join(f"<tr{' class=diff' if a != b and k != 'dataset folder' and k != 'spec text' else ''}>"
                f"<th>{esc(k)}</th><td>{esc(fmt(a))}</td><td>{esc(fmt(b))}</td></tr>" for k, a, b in rows)
    out = [f"<table class='kv'><thead><tr><th></th><th>previous</th><th>this</th></tr></thead>{t}</table>"]
    ch = d["changes"]
    out.append(f"<p class='headline'>{d['added'].height} baselines added, {d['removed'].height} removed, "
               f"{d['new_fail'].height} new failures, {d['fixed'].height} fixed, {d['level'].height} Level changes, "
               f"{ch.height} values moved beyond the tolerance.</p>")
    for key, title in (("new_fail", "New failures"), ("added", "Baselines added"), ("removed", "Baselines removed"),
                       ("fixed", "Failures fixed"), ("level", "Level changes")):
        out.append(f"<h3 id='changes-{key.replace('_', '-')}'>{title} ({d[key].height})</h3>")
        out.append(table_html(d[key]))
    out.append(f"<h3 id='changes-moved'>Moved beyond the tolerance ({ch.height})</h3>")
    out.append(f"<p>Tolerance: a value moved when |new − old| &gt; {atol:g} + {rtol:g}·max(|old|, |new|) in its "
               "own unit (a value that appeared or vanished, and a changed label, always counts; its relative "
               "change is ∞). Compared, on baselines ok in both: the hq metrics and their labels, the poles by "
               "label (Re λ and Im λ, upper half plane; ζ follows from them and is ill-conditioned at |λ| ≈ 0), the trim, the blade-mode frequencies and kinds, and the semi-analytical "
               "hq_sensitivities p·∂/∂p of ω_BW, τp and D (pole sensitivities are not compared). "
               "Sorted by relative change |Δ|/max(|old|, |new|).</p>")
    if ch.height:
        grp = (ch.group_by("table", "quantity", "configuration", "speed_kt")
               .agg(pl.len().alias("values"), pl.col("baseline_key").n_unique().alias("baselines"),
                    pl.col("delta").abs().max().alias("max |Δ|"), pl.col("relative").max().alias("max relative"))
               .sort(["max relative", "values"], descending=True, nulls_last=True))
        out.append("<p>By table, quantity, configuration and speed:</p>")
        out.append(table_html(grp, headers={"speed_kt": "speed (kt)"}, limit=400, what="groups"))
        out.append("<p>Individual values, largest relative change first:</p>")
        out.append(table_html(ch, headers={"speed_kt": "speed (kt)"}, digits=6, what="values"))
    return "".join(out)


# -------------------------------------------------------------- page


CSS = """
body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}
h1{font-size:1.5em}h2{border-bottom:1px solid #aaa;margin-top:1.6em}h3{font-size:1.05em}
table{border-collapse:collapse;font-size:12px;margin:.4em 0}td,th{border:1px solid #ccc;padding:2px 6px;
text-align:left;vertical-align:top}td.num{text-align:right;font-variant-numeric:tabular-nums}
table.kv th{background:#f3f3f3}tr.diff td{background:#fde0dd}
figure{margin:.6em 0}figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:13px;color:#333;max-width:1000px}.none{color:#555;font-style:italic}
.note{font-size:12px;color:#555}.wide{overflow-x:auto}.headline{font-weight:bold}nav a{margin-right:1em}pre{font-size:11px}
"""
# sets body[data-images-loaded="k/n"] once the page has loaded: k images decoded of n
LOAD_MARKER = ("<script>window.addEventListener('load',function(){var im=document.images,k=0;"
               "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)k++;}"
               "document.body.setAttribute('data-images-loaded',k+'/'+im.length);});</script>")


def build(args) -> str:
    t0 = time.perf_counter()
    ds = Dataset(args.dataset)
    old = Dataset(args.against) if args.against else None
    hq = ds.read("hq")
    poles = ds.read("poles", ["baseline_key", "configuration", "speed_kt", *ds.design_cols, "pole", "label",
                              "real_rad_s", "imag_rad_s", "omega_rad_s", "zeta", "stability"])
    floquet = pl.DataFrame()
    if poles is not None and "stability" in poles.columns:
        floquet = poles.filter(pl.col("stability") == "floquet").drop("stability")
        averaged = poles.filter(pl.col("stability") == "averaged").drop("stability")
        # the other sections show the averaged poles, or the exponents when they are all there is
        poles = averaged if averaged.height else floquet
    else:
        averaged = poles if poles is not None else pl.DataFrame()
    hs_cols = ["smooth"] if ds.has("hq_sensitivities") and "smooth" in pl.scan_parquet(
        table_glob(ds.folder, "hq_sensitivities")).collect_schema().names() else []
    hs = ds.read("hq_sensitivities", ["baseline_key", "smooth"]) if hs_cols else None
    body = {}
    body["summary"] = None  # filled last (carries the report's own time)
    if hq is None or hq.height == 0:
        for s in ("levels", "ads33", "fragile"):
            body[s] = "<p class='none'>no hq rows (the dataset stops before the hq step, or every baseline failed)</p>"
    else:
        body["levels"] = level_maps(ds, hq)
        body["ads33"] = ads33_section(ds, hq, boundaries())
        body["fragile"] = fragile_section(hq, hs)
    if poles is None or poles.height == 0:
        body["poles"] = "<p class='none'>no poles in this dataset</p>"
        agg, dropped = pl.DataFrame(), 0
    else:
        body["poles"] = poles_section(ds, poles)
        agg, dropped = sensitivity_data(ds, poles)
    body["floquet"] = floquet_section(ds, averaged, floquet)
    body["sensitivities"] = sensitivity_section(agg, dropped)
    body["ranking"] = ranking_section(agg)
    if old is not None:
        d = diff_data(ds, old, args.rtol, args.atol)
        body["changes"] = changes_section(ds, old, d, args.rtol, args.atol)
        if args.diff_csv:
            d["changes"].write_csv(args.diff_csv)
    else:
        body["changes"] = "<p class='none'>no previous dataset given (run with --against OLD_DATASET)</p>"
    body["summary"] = summary_section(ds, f"built in {time.perf_counter() - t0:.1f} s by scripts/nightly_report.py")
    name = ds.manifest.get("name", ds.folder.name)
    nav = "".join(f"<a href='#{k}'>{esc(t)}</a>" for k, t in SECTIONS)
    secs = "".join(f"<section id='{k}'><h2>{esc(t)}</h2>{body[k]}</section>" for k, t in SECTIONS)
    title = f"rotorsweep nightly report: {name}" + (f" against {old.folder}" if old else "")
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{esc(title)}</title>"
            f"<style>{CSS}</style></head><body><h1>{esc(title)}</h1><nav>{nav}</nav>{secs}{LOAD_MARKER}"
            "</body></html>")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dataset", type=Path, help="dataset folder (e.g. out/nightly)")
    p.add_argument("--against", type=Path, help="previous dataset to compare with")
    p.add_argument("--out", type=Path, required=True, help="HTML file to write")
    p.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance of the comparison (default 1e-6)")
    p.add_argument("--atol", type=float, default=1e-9,
                   help="absolute tolerance of the comparison, in each value's unit (default 1e-9)")
    p.add_argument("--diff-csv", type=Path, help="also write every moved value as CSV (with --against)")
    args = p.parse_args()
    if args.rtol < 0 or args.atol < 0 or not (math.isfinite(args.rtol) and math.isfinite(args.atol)):
        print("nightly_report: error: --rtol and --atol must be finite and ≥ 0", file=sys.stderr)
        return 2
    if args.diff_csv and not args.against:
        print("nightly_report: error: --diff-csv needs --against OLD_DATASET", file=sys.stderr)
        return 2
    try:
        page = build(args)
    except BadInput as e:
        print(f"nightly_report: error: {e}", file=sys.stderr)
        return 2
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(page, encoding="utf-8")
    tmp.replace(args.out)
    print(f"{args.out}: {len(page.encode('utf-8'))} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
