"""The worked optimization (scripts/optimize_rotor.py) as CI runs it and
docs/python.md reports it: torsion, flap and lag stiffness of five spanwise
stations (15 design variables), hover and 80 kt, SLSQP with total gradients and
with OpenMDAO's finite differences; each optimum re-analysed by a fresh
`rotorsweep run` of its spec."""
import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "optimize_rotor.py"


def load_script():
    spec = importlib.util.spec_from_file_location("optimize_rotor", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_optimum_is_confirmed_by_the_cli(binary, tmp_path):
    opt = load_script()
    assert opt.main(["--problem", "stations", "--gradients", "total", "fd",
                     "--binary", binary, "--out", str(tmp_path), "--no-plots"]) == 0
    s = json.loads((tmp_path / "optimize_summary.json").read_text())
    assert len(s["results"][0]["x"]) == 15 and s["speeds_kt"] == [0.0, 80.0]
    total, fd = s["results"]
    for r in (total, fd):
        assert r["success"], r["message"]
        # the fresh CLI analysis of the optimum meets every constraint
        assert r["cli"]["feasible"], r["cli"]
        assert r["cli"]["status"] == ["ok", "ok"]
        # and agrees with what the optimizer saw (the package equals the CLI)
        for k, v in r["outputs"].items():
            assert r["cli"][k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
    # the target was not met at the nominal design: the optimum moved, to the
    # boundary of the ζ constraint at the speed where the mode is least damped
    worst = min(s["nominal_zeta"], key=s["nominal_zeta"].get)
    assert s["nominal_zeta"][worst] < s["target_zeta"]
    assert total["cli"][f"zeta_{worst}kt"] == pytest.approx(s["target_zeta"], abs=1e-6)
    assert total["objective"] > 0
    # the component asked only for what the variables use: one span per variable
    assert total["sensitivity_pairs"] == [15, 15]
    # finite differences reach the same design with at least 5x the analyses
    assert fd["objective"] == pytest.approx(total["objective"], rel=1e-2)
    # and the same multipliers, to 5e-3: the optimum is flat along some (measured
    # with the objective scaled to a unit Hessian: 1.3e-4 at most, EI_lag of
    # elements 3-4; at the old scale of 100 the runs stopped 0.017 apart)
    for k in total["x"]:
        assert fd["x"][k] == pytest.approx(total["x"][k], abs=5e-3), k
    # the designs analysed (a `total` gradient re-runs its design's analysis with
    # the sensitivities: `analyses` counts both runs)
    ratio = fd["designs_analysed"] / total["designs_analysed"]
    print(f"designs: total {total['designs_analysed']}, fd {fd['designs_analysed']} ({ratio:.2f}x); "
          f"analyses: total {total['analyses']}, fd {fd['analyses']}")
    assert ratio >= 5.0, (total["designs_analysed"], fd["designs_analysed"])
