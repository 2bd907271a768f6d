#!/usr/bin/env python3
"""A worked design optimization with rotorsweep's OpenMDAO component.

The problem a rotor designer would pose on the BO-105-like rotor: the least
change of the element-wise blade stiffnesses that raises the damping ratio of
the rotor's least-damped mode to a target, at hover and at 80 kt, while both
attitude axes' ADS-33 metrics stay inside Level 1 of the shipped boundaries
(signed distance D ≥ 0, pitch and roll, both speeds; an axis already outside
Level 1 at the nominal design — hover roll of the shipped model, Level 3 — is
reported, not constrained: its D jumps where the phase fit changes branch),
every multiplier within [lower, upper]:

    minimise   Σ_k w_k (s_k − 1)²          (w_k: the span fraction of group k)
    subject to ζ_mode(V) ≥ ζ_target,  D_axis(V) ≥ 0,   V ∈ {0, 80} kt
               lower ≤ s_k ≤ upper

The design variables s_k multiply GJ, EI_flap or EI_lag on a group of blade
elements (design.station blocks). The mode is the least-damped `rotor.*` pole
of the nominal design (lowest ζ over the speeds; its label is carried to every
design) and ζ_target its lowest nominal ζ + 0.0008 (--zeta-increase).

It runs OpenMDAO's ScipyOptimizeDriver (SLSQP) with the gradients from
rotorsweep's total sensitivities, from the frozen (semi-analytical) ones and
from OpenMDAO's finite differences, reports iterations, analyses and wall time
of each, re-analyses each optimum with a fresh `rotorsweep run` of its spec
(the CLI) and checks the constraints there, and plots the element-wise stiffness
change and the constraint history.

    python scripts/optimize_rotor.py --out out/optimize            # 15 variables, 3 gradients
    python scripts/optimize_rotor.py --problem thirds --gradients total fd
    python scripts/optimize_rotor.py --problem elements40 --gradients total fd --out out/optimize40
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import warnings

import numpy as np
import openmdao.api as om
import polars as pl
from openmdao.utils.om_warnings import DerivativesWarning

import rotorsweep
from rotorsweep.openmdao import RotorsweepComponent, design_variable, hq_output, pole_output

# Every run starts at s_k = 1, the minimum of the objective Σ w_k (s_k − 1)²: its gradient
# is exactly zero there, and OpenMDAO's driver says so once per run ("f cannot be
# impacted by the design variables ... at the current design point"). Expected, not a
# fault: that one warning is silenced (any other zero row or column still warns).
warnings.filterwarnings(
    "ignore", category=DerivativesWarning,
    message=r"(?s)The following constraints or objectives cannot be impacted .*:\n  f, inds=\[0\]\n?$")

ELEMENTS = 10  # of the bo105 blade
PROPERTIES = ("GJ", "EI_flap", "EI_lag")
# elements of the blade a problem is posed on (the shipped blade's unless named)
PROBLEM_ELEMENTS = {"elements40": 40}
PROBLEMS = {
    # the problem CI runs and docs/python.md reports: torsion, flap and lag
    # stiffness of five spanwise stations (elements 1-2 at the root … 9-10 at the
    # tip), 15 design variables
    "stations": [(p, [e, e + 1]) for p in PROPERTIES for e in range(1, ELEMENTS, 2)],
    # the three stiffnesses on root, mid and tip thirds, 9 design variables
    "thirds": [(p, g) for p in PROPERTIES for g in ([1, 2, 3], [4, 5, 6, 7], [8, 9, 10])],
    # GJ, EI_flap and EI_lag of every element of a 40-element blade (the shipped
    # configuration with blade.elements = 40): 120 design variables
    "elements40": [(p, [e]) for p in PROPERTIES for e in range(1, 41)],
}


def problem_config(args) -> str:
    """The configuration a problem is posed on: the shipped one, or a copy of it
    with the problem's element count (written beside the results)."""
    n = PROBLEM_ELEMENTS.get(args.problem)
    if n is None:
        return args.config
    root = Path(__file__).resolve().parent.parent
    text = (root / "data" / "configurations" / f"{args.config}.toml").read_text()
    lines = [f"elements = {n}" if line.startswith("elements = ") else line for line in text.splitlines()]
    path = (args.out / f"{args.config}-{n}-elements.toml").resolve()
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def problem_elements(args) -> int:
    return PROBLEM_ELEMENTS.get(args.problem, ELEMENTS)


def nominal(config: str, speeds) -> tuple[str, dict, dict]:
    """The least-damped `rotor.*` pole of the nominal design (lowest ζ over the
    speeds, by label), its ζ at each speed and the nominal ADS-33 distances."""
    zeta, dist = {}, {}
    for v in speeds:
        t = rotorsweep.analyze(config, v, methods=None, analysis={"through": "hq"})
        p = t["poles"].filter(pl.col("label").str.starts_with("rotor.") & (pl.col("imag_rad_s") >= 0))
        zeta[v] = dict(zip(p["label"], p["zeta"]))
        for r in t["hq"].iter_rows(named=True):
            dist[(v, r["axis"])] = r["distance_level1"]
    common = set.intersection(*(set(z) for z in zeta.values()))
    label = min(common, key=lambda lab: min(zeta[v][lab] for v in speeds))
    return label, {v: zeta[v][label] for v in speeds}, dist


class DesignChange(om.ExplicitComponent):
    """The objective f = Σ_k w_k (s_k − 1)² and its gradient 2 w_k (s_k − 1),
    analytic: an `ExecComp` of the same sum takes its partials by complex step,
    one evaluation of the whole sum per variable (970 evaluations, 0.37 s of a
    4 s run at 120 variables, measured)."""

    def initialize(self):
        self.options.declare("weights", types=dict)

    def setup(self):
        for name in self.options["weights"]:
            self.add_input(name, val=1.0)
        self.add_output("f", val=0.0)
        self.declare_partials("f", list(self.options["weights"]))

    def compute(self, inputs, outputs):
        outputs["f"] = sum(w * (inputs[n][0] - 1.0) ** 2 for n, w in self.options["weights"].items())

    def compute_partials(self, inputs, partials):
        for n, w in self.options["weights"].items():
            partials["f", n] = 2.0 * w * (inputs[n][0] - 1.0)


def dv_name(parameter: str, group) -> str:
    return f"{parameter}_all" if group is None else f"{parameter}_{group[0]}_{group[-1]}"


def build_problem(args, gradient: str, label: str, target: float, d_lower: dict):
    dvs = [design_variable(dv_name(p, g), p, g) for p, g in PROBLEMS[args.problem]]
    outputs = []
    for v in args.speeds:
        outputs.append(pole_output("zeta", v, label) | {"name": f"zeta_{v:g}kt"})
        for axis in ("pitch", "roll"):
            # an unconstrained D is reported, not differentiated
            outputs.append(hq_output("distance_level1", v, axis)
                           | {"name": f"D_{axis}_{v:g}kt", "partials": (v, axis) in d_lower})
    prob = om.Problem(reports=False)
    comp = RotorsweepComponent(config=args.config, speeds_kt=list(args.speeds), design_vars=dvs,
                               outputs=outputs, gradient=gradient, threads=args.threads)
    model = prob.model
    model.add_subsystem("rotor", comp, promotes=["*"])
    n_el = problem_elements(args)
    weights = {d["name"]: 1.0 if d["elements"] is None else len(d["elements"]) / n_el for d in dvs}
    model.add_subsystem("change", DesignChange(weights=weights), promotes=["*"])
    for d in dvs:
        model.add_design_var(d["name"], lower=args.lower, upper=args.upper)
    # the objective scaled so that its Hessian, diag(2 w), has a largest entry of
    # one: SLSQP's quasi-Newton matrix starts at the identity, so it then starts
    # right where the objective's curvature decides the step. Scaled by 100 (5 on
    # the 120-variable problem's diagonal) the runs took 28 and 53 iterations and
    # stalled at a point that met the optimality conditions to 6e-5 (measured),
    # alternating between the boundary and steps 1e-5 outside it
    model.add_objective("f", scaler=1.0 / (2.0 * max(weights.values())))
    for v in args.speeds:
        model.add_constraint(f"zeta_{v:g}kt", lower=target, scaler=100.0)
        for axis in ("pitch", "roll"):
            if (v, axis) in d_lower:
                model.add_constraint(f"D_{axis}_{v:g}kt", lower=d_lower[(v, axis)])
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=args.tol, maxiter=args.maxiter, disp=False)
    prob.driver.add_recorder(rec := om.SqliteRecorder(str(args.out / f"cases_{gradient}.sql")))
    prob.driver.recording_options["includes"] = ["*"]
    prob.setup()
    return prob, comp, dvs


def cli_check(args, comp, x: dict, label: str, target: float, d_lower: dict, gradient: str) -> dict:
    """Re-analyses the design with a fresh `rotorsweep run` of its spec."""
    spec = rotorsweep.build_spec(args.config, list(args.speeds), comp.design(x), None,
                                 analysis={"through": "hq"}, name=f"optimum-{gradient}")
    work = Path(tempfile.mkdtemp(prefix="rotorsweep-opt-"))
    (work / "spec.toml").write_text(rotorsweep.spec_toml(spec))
    subprocess.run([args.binary, "run", str(work / "spec.toml"), "--out", str(work), "--quiet"], check=True)
    root = work / spec["name"]
    poles = pl.read_parquet(root / "poles" / "*.parquet")
    hq = pl.read_parquet(root / "hq" / "*.parquet")
    status = pl.read_parquet(root / "baselines" / "*.parquet")["status"].to_list()
    out = {"status": status}
    ok = all(s == "ok" for s in status)
    for v in args.speeds:
        z = poles.filter((pl.col("speed_kt") == v) & (pl.col("label") == label) & (pl.col("imag_rad_s") >= 0))["zeta"][0]
        out[f"zeta_{v:g}kt"] = z
        ok &= z >= target - args.feas_tol
        for axis in ("pitch", "roll"):
            d = hq.filter((pl.col("speed_kt") == v) & (pl.col("axis") == axis))["distance_level1"][0]
            out[f"D_{axis}_{v:g}kt"] = d
            if (v, axis) in d_lower:
                ok &= d is not None and d >= d_lower[(v, axis)] - args.feas_tol
    out["feasible"] = bool(ok)
    out["spec"] = str(work / "spec.toml")
    return out


def run_one(args, gradient: str, label: str, target: float, d_lower: dict) -> dict:
    prob, comp, dvs = build_problem(args, gradient, label, target, d_lower)
    t0 = time.perf_counter()
    result = prob.run_driver()
    wall = time.perf_counter() - t0
    x = {d["name"]: float(prob.get_val(d["name"])[0]) for d in dvs}
    res = prob.driver._scipy_optimize_result  # scipy's OptimizeResult
    summary = {
        "gradient": gradient,
        "success": bool(result.success),
        "message": str(getattr(res, "message", "")),
        "iterations": int(res.nit),  # SLSQP's major iterations
        "function_evaluations": int(res.nfev),
        "gradient_evaluations": int(res.njev),
        "driver_iterations": int(prob.driver.iter_count),
        "designs_analysed": comp.evaluations,
        "analyses": comp.analyses,
        "sensitivity_pairs": list(comp.sensitivity_pairs()) if gradient != "fd" else None,
        "wall_s": wall,
        "objective": float(prob.get_val("f")[0]),
        "x": x,
        "outputs": {o.name: float(prob.get_val(o.name)[0]) for o in comp._outs},
    }
    cr = om.CaseReader(str(args.out / f"cases_{gradient}.sql"))
    summary["history"] = [
        {k: float(np.asarray(c.get_val(k)).ravel()[0]) for k in ["f", *summary["outputs"]]}
        for c in (cr.get_case(i) for i in cr.list_cases("driver", out_stream=None))
    ]
    summary["cli"] = cli_check(args, comp, x, label, target, d_lower, gradient)
    prob.cleanup()
    return summary


def plot(args, results: list[dict], target: float):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    groups = PROBLEMS[args.problem]
    n_el = problem_elements(args)
    elements = np.arange(1, n_el + 1)
    for k, p in enumerate(("GJ", "EI_flap", "EI_lag")):
        for r, style in zip(results, ("-", "--", ":")):
            s = np.ones(n_el)
            for (q, g) in groups:
                if q == p:
                    idx = slice(None) if g is None else np.array(g) - 1
                    s[idx] *= r["x"][dv_name(q, g)]
            ax[k].step(elements, 100 * (s - 1), where="mid", ls=style, label=r["gradient"])
        ax[k].set_title(p)
        ax[k].set_xlabel("blade element (1 = root)")
        ax[k].axhline(0, color="k", lw=0.5)
    ax[0].set_ylabel("stiffness change, %")
    ax[0].legend()
    fig.tight_layout()
    fig.savefig(args.out / "optimize_stiffness_change.png", dpi=120)

    n = len(results)
    fig, ax = plt.subplots(2, n, figsize=(4.4 * n, 6.2), squeeze=False, sharey="row")
    for k, r in enumerate(results):
        h = r["history"]
        it = np.arange(len(h))
        for v in args.speeds:
            ax[0, k].plot(it, [1e3 * (c[f"zeta_{v:g}kt"] - target) for c in h], "-o", ms=2.5, lw=1,
                          label=f"{v:g} kt")
            for axis in ("pitch", "roll"):
                key = f"D_{axis}_{v:g}kt"
                if key in h[0]:
                    ax[1, k].plot(it, [c[key] for c in h], "-o", ms=2.5, lw=1, label=f"{axis} {v:g} kt")
        ax[0, k].set_title(f"{r['gradient']}: {r['iterations']} iterations, {r['analyses']} analyses")
        ax[0, k].axhline(0, color="k", lw=0.8)
        ax[1, k].axhline(0, color="k", lw=0.8)
        ax[1, k].set_xlabel("driver evaluation")
        ax[0, k].legend(fontsize=7)
        ax[1, k].legend(fontsize=7)
    # short labels on two lines: the long one ran into the lower row's and was clipped at the top
    ax[0, 0].set_ylabel("10³ (ζ − ζ_target)\nleast-damped rotor mode")
    ax[1, 0].set_ylabel("ADS-33 distance D\n(Level 1: D ≥ 0)")
    fig.align_ylabels(ax[:, 0])
    fig.tight_layout()
    fig.savefig(args.out / "optimize_constraints.png", dpi=120)


def main(argv=None) -> int:
    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="bo105")
    ap.add_argument("--problem", choices=sorted(PROBLEMS), default="stations")
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.0, 80.0])
    ap.add_argument("--gradients", nargs="+", default=["total", "fd", "semi_analytical"],
                    choices=["total", "fd", "semi_analytical"])
    ap.add_argument("--zeta-increase", type=float, default=0.0008,
                    help="target ζ = the nominal ζ of the mode (lowest over the speeds) + this")
    ap.add_argument("--lower", type=float, default=0.5)
    ap.add_argument("--upper", type=float, default=2.0)
    # SLSQP's tolerance on the scaled objective (0.28 at the 15-variable optimum,
    # 1.26 at the 120-variable one): 1e-6 asks for 4e-6 and 8e-7 of it
    ap.add_argument("--tol", type=float, default=1e-6)
    # SLSQP's iteration limit: the runs need 7-10 iterations; the limit is a guard,
    # not a stopping rule
    ap.add_argument("--maxiter", type=int, default=100)
    ap.add_argument("--feas-tol", type=float, default=1e-6, help="constraint tolerance of the CLI check")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--binary", default=os.environ.get("ROTORSWEEP_BIN", str(root / "target/release/rotorsweep")))
    ap.add_argument("--out", type=Path, default=Path("out/optimize"))
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    args.config = problem_config(args)

    label, zeta0, dist0 = nominal(args.config, args.speeds)
    target = min(zeta0.values()) + args.zeta_increase
    # Level 1 (D ≥ 0) where the nominal design has it; an axis already outside
    # Level 1 at the nominal design is reported, not constrained (hover roll of the
    # shipped model: Level 3, and its D jumps where the phase fit changes branch)
    d_lower = {k: 0.0 for k, d in dist0.items() if d >= 0.0}
    for v in args.speeds:
        print(f"nominal {v:g} kt: ζ({label}) = {zeta0[v]:.6f}; D: "
              + ", ".join(f"{a} {dist0[(v, a)]:.4f}" for a in ("pitch", "roll")))
    print(f"mode {label}: target ζ ≥ {target:.6f} at {args.speeds} kt; D ≥ "
          + ", ".join(f"{a} {v:g} kt" for (v, a) in d_lower) + " (others unconstrained)"
          + f"; problem {args.problem}: {len(PROBLEMS[args.problem])} design variables")
    print("start: every multiplier 1, the objective's minimum (its gradient there is zero: "
          "OpenMDAO's warning about it is expected and silenced)")
    results = []
    for g in args.gradients:
        r = run_one(args, g, label, target, d_lower)
        results.append(r)
        print(f"{g:16s} success={r['success']} iterations={r['iterations']} (nfev {r['function_evaluations']}, "
              f"njev {r['gradient_evaluations']}) designs={r['designs_analysed']} "
              f"analyses={r['analyses']} wall={r['wall_s']:.1f}s objective={r['objective']:.6g} "
              f"cli_feasible={r['cli']['feasible']}  ({r['message']})")
        print("    x = " + ", ".join(f"{k}={v:.4f}" for k, v in r["x"].items()))
        print("    cli: " + ", ".join(f"{k}={v:.5f}" for k, v in r["cli"].items() if k.startswith(("zeta", "D_"))))
    by = {r["gradient"]: r for r in results}
    if "total" in by and "fd" in by:
        ratio = by["fd"]["analyses"] / by["total"]["analyses"]
        print(f"fd / total: {ratio:.2f}x the analyses, objective "
              f"{by['fd']['objective'] / by['total']['objective'] - 1:+.2e} relative, "
              f"{by['fd']['wall_s'] / by['total']['wall_s']:.2f}x the wall time")
    summary = {"label": label, "target_zeta": target, "problem": args.problem,
               "nominal_zeta": {f"{v:g}": z for v, z in zeta0.items()},
               "nominal_distance": {f"{v:g}kt_{a}": d for (v, a), d in dist0.items()},
               "constrained_distances": [f"{v:g}kt_{a}" for (v, a) in d_lower],
               "speeds_kt": args.speeds, "results": results}
    (args.out / "optimize_summary.json").write_text(json.dumps(summary, indent=1))
    if not args.no_plots:
        plot(args, results, target)
    print(f"wrote {args.out}/optimize_summary.json" + ("" if args.no_plots else
          ", optimize_stiffness_change.png, optimize_constraints.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
