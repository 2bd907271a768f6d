#!/usr/bin/env python3
"""Exact versus linearly extrapolated poles for a ±10 % stiffness change (the
paper's Tables 3 and 4).

Needs a dataset with, for one configuration and speed, baselines at the
nominal design and at scale 1 ± Δ of the parameter (default GJ: gj_scale 0.9,
1.0, 1.1, every other design value nominal) and semi-analytical sensitivities
of the nominal baseline (`pole_sensitivities`, element 0 = spanwise-uniform
change), e.g. `rotorsweep run sweeps/paper-bo105.toml`:

    python scripts/extrapolation_table.py out/paper-bo105 --speed 0
    python scripts/extrapolation_table.py out/paper-uh60 --speed 0 --delta 0.1 --markdown table4.md

For each pole of the nominal baseline (one row per complex-conjugate pair,
the member with positive imaginary part), sorted by frequency as in the paper:
ω (1/rev) and ζ at the baseline; "exact" at the perturbed baseline (the pole
with the same `label`, the nearest to the extrapolated one if several share
it, else the one nearest in ω among those no label claimed; the `match`
column says which); extrapolated to first order,
λ + (∂λ/∂p)·Δp with Δp = Δ·p, i.e. λ + Δ·(d_real_rel + i·d_imag_rel), and ω, ζ
of that λ; and the relative errors 100·(extrapolated − exact)/|exact| in %.
Then the largest |error| of ω and of ζ.

For a spanwise-uniform GJ (both shipped configurations) gj_scale = 1.1 is
exactly the paper's "+10 %" (a constant increment 0.1·GJ(0.75 R) along the
span), and element 0's p is GJ(0.75 R).

"Extrapolated" is, as in the paper, the eigenvalues of the extrapolated
matrix A + (dA/dp)·Δp (Eq. 30-31) when the dataset has them (table
`extrapolated_poles`, spec key `[sensitivities] extrapolation_steps`, as in
the paper specs); otherwise, or with `--first-order`, the first-order poles
λ + (∂λ/∂p)·Δp of `pole_sensitivities`, which agree with it to first order in
Δp and add the curvature of λ(p). Both neglect trim and mode-shape changes,
which the "exact" poles include.
"""
from __future__ import annotations

import argparse
import cmath
import sys
from pathlib import Path

import polars as pl

sys.path.insert(0, str(Path(__file__).parent))
from rotorsweep_dataset import markdown_table, read_table  # noqa: E402

SCALE_COLUMN = {"GJ": "gj_scale", "EI_flap": "ei_flap_scale", "EI_lag": "ei_lag_scale"}
KEY_COLUMNS = {"baseline", "baseline_key", "configuration", "speed_kt"}
ZERO_POLE_PER_REV = 1e-6  # |λ|/Ω below this: a zero pole, relative errors are meaningless


def design_columns(baselines: pl.DataFrame) -> list[str]:
    """Every design column (uniform and station-wise scales)."""
    return [c for c in baselines.columns if c.endswith("_scale") and c not in KEY_COLUMNS]


def pick_baseline(baselines: pl.DataFrame, config: str, speed: float, scale_col: str, value: float) -> int | None:
    """The baseline at `scale_col = value` with every other design value 1."""
    cond = (pl.col("configuration") == config) & (pl.col("speed_kt") == speed) & (
        (pl.col(scale_col) - value).abs() < 1e-9
    )
    for c in design_columns(baselines):
        if c != scale_col:
            cond = cond & ((pl.col(c) - 1.0).abs() < 1e-9)
    sel = baselines.filter(cond)
    return int(sel["baseline"][0]) if sel.height else None


def rotor_speed(poles: pl.DataFrame) -> float:
    """Ω from the poles table (omega_rad_s / omega_per_rev)."""
    p = poles.filter(pl.col("omega_per_rev") > 1e-6)
    return float((p["omega_rad_s"] / p["omega_per_rev"]).median())


def omega_zeta(lam: complex, omega_rotor: float) -> tuple[float, float]:
    w = abs(lam)
    return w / omega_rotor, (-lam.real / w if w > 0 else 1.0)


def match_pole(target: complex, label: str, perturbed: pl.DataFrame, omega_rotor: float,
               used: set[int]) -> tuple[dict, str] | None:
    """The perturbed baseline's pole that continues the nominal one: same
    label (nearest to `target` if several), else — `label` None — the one
    nearest in ω among the poles not `used` by another match."""
    if label is not None:
        same = perturbed.filter(pl.col("label") == label)
        if same.is_empty():
            return None
        key = [abs(complex(r, i) - target) for r, i in zip(same["real_rad_s"], same["imag_rad_s"])]
        how = "label+nearest" if same.height > 1 else "label"
    else:
        same = perturbed.filter(~pl.col("pole").is_in(list(used)))
        if same.is_empty():
            same = perturbed
        key = [abs(abs(target) / omega_rotor - w) for w in same["omega_per_rev"]]
        how = "nearest_omega"
    return same.row(min(range(len(key)), key=key.__getitem__), named=True), how


def rel_err(extrapolated: float, exact: float, small: bool) -> float | None:
    if small or exact == 0:
        return None
    return 100.0 * (extrapolated - exact) / abs(exact)


def first_order_poles(nominal: pl.DataFrame, sens: pl.DataFrame, delta: float) -> dict[int, complex | None]:
    """λ + Δ·(d_real_rel + i·d_imag_rel) of every nominal pole."""
    d = {r["pole"]: r for r in sens.iter_rows(named=True)}
    out = {}
    for p in nominal.iter_rows(named=True):
        s = d.get(p["pole"])
        lam0 = complex(p["real_rad_s"], p["imag_rad_s"])
        ok = s is not None and s["d_real_rel"] is not None and s["d_imag_rel"] is not None
        out[p["pole"]] = lam0 + delta * complex(s["d_real_rel"], s["d_imag_rel"]) if ok else None
    return out


def matrix_poles(xp: pl.DataFrame) -> dict[int, complex]:
    """The eigenvalues of A + (dA/dp)·Δp, by the nominal pole they continue."""
    return {r["pole"]: complex(r["real"], r["imag"]) for r in xp.iter_rows(named=True)}


def extrapolation_rows(nominal: pl.DataFrame, perturbed: pl.DataFrame,
                       extrapolated: dict[int, complex | None]) -> pl.DataFrame:
    """One row per nominal pole (imag ≥ 0): baseline, exact and extrapolated
    ω and ζ with relative errors."""
    omega_rotor = rotor_speed(nominal)
    half = perturbed.filter(pl.col("imag_rad_s") >= 0)
    todo = []
    for p in nominal.filter(pl.col("imag_rad_s") >= 0).iter_rows(named=True):
        lam0 = complex(p["real_rad_s"], p["imag_rad_s"])
        todo.append((p, lam0, extrapolated.get(p["pole"])))
    # label matches first, then the rest by ω among the poles left over
    matched = {}
    for p, lam0, lam_x in todo:
        m = match_pole(lam_x if lam_x is not None else lam0, p["label"], half, omega_rotor, set())
        if m is not None:
            matched[p["pole"]] = m
    used = {m[0]["pole"] for m in matched.values()}
    for p, lam0, lam_x in todo:
        if p["pole"] not in matched:
            matched[p["pole"]] = match_pole(lam_x if lam_x is not None else lam0, None, half, omega_rotor, used)
            used.add(matched[p["pole"]][0]["pole"])
    rows = []
    for p, lam0, lam_x in todo:
        exact, how = matched[p["pole"]]
        w_e, z_e = exact["omega_per_rev"], exact["zeta"]
        w_x, z_x = omega_zeta(lam_x, omega_rotor) if lam_x is not None else (None, None)
        small = abs(lam0) / omega_rotor < ZERO_POLE_PER_REV
        rows.append(dict(
            pole=p["pole"], label=p["label"],
            omega_baseline=p["omega_per_rev"], omega_exact=w_e, omega_extrapolated=w_x,
            omega_err_pct=rel_err(w_x, w_e, small) if w_x is not None else None,
            zeta_baseline=p["zeta"], zeta_exact=z_e, zeta_extrapolated=z_x,
            zeta_err_pct=rel_err(z_x, z_e, small) if z_x is not None else None,
            match=how if exact["label"] == p["label"] else f"{how}:{exact['label']}",
        ))
    schema = {"pole": pl.Int64, "label": pl.String, "match": pl.String}
    df = pl.DataFrame(rows, schema_overrides=schema, infer_schema_length=None)
    return df.sort("omega_baseline", descending=True).with_row_index("N", offset=1)


def sensitivities_of(ps: pl.DataFrame, baseline: int, parameter: str, element: int, method: str) -> pl.DataFrame:
    sel = ps.filter(
        (pl.col("baseline") == baseline) & (pl.col("parameter") == parameter)
        & (pl.col("element") == element) & (pl.col("method") == method)
    )
    if method not in ("semi_analytical", "total") and sel.height:
        # an FD method: the smallest step written
        sel = sel.filter(pl.col("step") == sel["step"].min())
    return sel


def max_errors(t: pl.DataFrame) -> str:
    out = []
    for col, name in (("omega_err_pct", "ω"), ("zeta_err_pct", "ζ")):
        v = t.filter(pl.col(col).is_not_null())
        if v.is_empty():
            out.append(f"max |error| {name}: n/a")
            continue
        r = v.sort(pl.col(col).abs(), descending=True).row(0, named=True)
        out.append(f"max |error| {name}: {abs(r[col]):.3f} % (N {r['N']}, {r['label']})")
    # relative ζ errors explode for lightly damped poles: the absolute one too
    v = t.filter(pl.col("zeta_extrapolated").is_not_null() & pl.col("zeta_err_pct").is_not_null()) \
        .with_columns(dz=(pl.col("zeta_extrapolated") - pl.col("zeta_exact")).abs())
    if v.height:
        r = v.sort("dz", descending=True).row(0, named=True)
        out.append(f"max |Δζ| {r['dz']:.2g} (N {r['N']}, {r['label']})")
    return "; ".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("datasets", type=Path, nargs="+")
    ap.add_argument("--config", help="configuration (default: every one in the datasets)")
    ap.add_argument("--speed", type=float, action="append", help="speed in kt (repeatable; default: all)")
    ap.add_argument("--parameter", default="GJ", choices=list(SCALE_COLUMN))
    ap.add_argument("--delta", type=float, default=0.1, help="relative change (default %(default)s)")
    ap.add_argument("--element", type=int, default=0, help="sensitivity element (default 0 = uniform)")
    ap.add_argument("--method", default="semi_analytical",
                    choices=["semi_analytical", "total", "fd_no_retrim", "fd_retrim"])
    ap.add_argument("--first-order", action="store_true",
                    help="extrapolate the poles to first order even when the dataset has the matrix extrapolation")
    ap.add_argument("--markdown", type=Path, help="also write the tables to this file")
    a = ap.parse_args()

    baselines = pl.concat([read_table(d, "baselines").filter(pl.col("status") == "ok") for d in a.datasets],
                          how="diagonal_relaxed")
    poles = pl.concat([read_table(d, "poles") for d in a.datasets], how="diagonal_relaxed")
    ps = pl.concat([read_table(d, "pole_sensitivities") for d in a.datasets], how="diagonal_relaxed")
    xps = [read_table(d, "extrapolated_poles") for d in a.datasets if (d / "extrapolated_poles").is_dir()]
    xp = pl.concat(xps, how="diagonal_relaxed") if xps else None
    # baseline numbers are per dataset: key everything on baseline_key (a
    # baseline in several datasets counts once)
    baselines = baselines.unique(subset=["baseline_key"], keep="first", maintain_order=True)
    poles = poles.unique(subset=["baseline_key", "pole"], keep="first", maintain_order=True)
    ps = ps.unique(subset=["baseline_key", "pole", "parameter", "element", "method", "step"], keep="first",
                   maintain_order=True)
    num = {k: i for i, k in enumerate(baselines["baseline_key"].to_list())}
    fix = lambda df: df.with_columns(baseline=pl.col("baseline_key").replace_strict(num, default=-1))  # noqa: E731
    baselines, poles, ps = fix(baselines), fix(poles), fix(ps)
    if xp is not None:
        if "method" not in xp.columns:  # datasets from before the total method
            xp = xp.with_columns(method=pl.lit("semi_analytical"))
        xp = fix(xp.unique(subset=["baseline_key", "pole", "parameter", "element", "method", "relative_step"],
                           keep="first", maintain_order=True))
    col = SCALE_COLUMN[a.parameter]

    conds = baselines.select("configuration", "speed_kt").unique().sort(["configuration", "speed_kt"])
    if a.config:
        conds = conds.filter(pl.col("configuration") == a.config)
    if a.speed:
        conds = conds.filter(pl.col("speed_kt").is_in(a.speed))
    text, found = [], 0
    for config, speed in conds.rows():
        b0 = pick_baseline(baselines, config, speed, col, 1.0)
        if b0 is None:
            continue
        sens = sensitivities_of(ps, b0, a.parameter, a.element, a.method)
        if sens.is_empty():
            print(f"{config} {speed:g} kt: no {a.method} {a.parameter} element-{a.element} sensitivities", file=sys.stderr)
            continue
        for sign in (+1, -1):
            b1 = pick_baseline(baselines, config, speed, col, 1.0 + sign * a.delta)
            if b1 is None:
                continue
            found += 1
            nominal = poles.filter(pl.col("baseline") == b0)
            how = "first-order poles λ + (∂λ/∂p)Δp"
            extrapolated = first_order_poles(nominal, sens, sign * a.delta)
            if xp is not None and not a.first_order and a.method in ("semi_analytical", "total") \
                    and a.element == 0:
                rows = xp.filter((pl.col("baseline") == b0) & (pl.col("parameter") == a.parameter)
                                 & (pl.col("element") == 0) & (pl.col("method") == a.method)
                                 & ((pl.col("relative_step") - sign * a.delta).abs() < 1e-12))
                if rows.height:
                    extrapolated = matrix_poles(rows)
                    how = "eigenvalues of A + (dA/dp)Δp"
            t = extrapolation_rows(nominal, poles.filter(pl.col("baseline") == b1), extrapolated)
            fmt = {c: "{:.4f}" for c in t.columns}
            fmt.update(omega_err_pct="{:+.2f}", zeta_err_pct="{:+.2f}")
            text.append(f"## {config} {speed:g} kt: Δ{a.parameter} = {sign * a.delta * 100:+g} % "
                        f"({col} {1 + sign * a.delta:g}; {a.method}, element {a.element}; {how})\n")
            text.append(markdown_table(t.drop("pole"), fmt) + "\n")
            text.append(max_errors(t) + "\n")
    if not found:
        sys.exit(f"no configuration/speed with {col} = 1 and 1 ± {a.delta} baselines and {a.method} sensitivities")
    out = "\n".join(text)
    print(out)
    if a.markdown:
        a.markdown.write_text(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
