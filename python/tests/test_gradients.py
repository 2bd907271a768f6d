"""Total sensitivities through the package against central finite differences of
the package's own re-analyses (re-trimmed designs: what `total` differentiates),
and the OpenMDAO component's partials against OpenMDAO's finite differences."""
import numpy as np
import openmdao.api as om
import polars as pl
import pytest

import rotorsweep
from rotorsweep.openmdao import RotorsweepComponent, design_variable, hq_output, pole_output, trim_output

SPEED = 80.0
LABEL = "rotor.lag1.advancing"
DVS = [design_variable("gj_out", "GJ", [6, 7, 8, 9, 10]), design_variable("lag_in", "EI_lag", [1, 2, 3, 4, 5])]
OUTPUTS = [pole_output("zeta", SPEED, LABEL), pole_output("omega_per_rev", SPEED, LABEL),
           hq_output("distance_level1", SPEED, "pitch"), hq_output("tau_p_s", SPEED, "roll"),
           trim_output("collective_deg", SPEED), trim_output("longitudinal_cyclic_deg", SPEED)]


def component(gradient):
    return RotorsweepComponent(config="bo105", speeds_kt=[SPEED], design_vars=DVS, outputs=OUTPUTS,
                               gradient=gradient)


def test_total_sensitivities_match_central_differences_of_reanalyses():
    """Element 7's GJ: the `total` row of the tables against (f(p+h) − f(p−h))/2h of
    two re-trimmed analyses with the element's GJ scaled by 1 ± 1e-4."""
    t = rotorsweep.analyze("bo105", SPEED, methods=["total"],
                           sensitivities={"parameters": ["GJ"], "elements": [7]})
    pole = t["poles"].filter((pl.col("label") == LABEL) & (pl.col("imag_rad_s") >= 0))["pole"][0]
    s = t["pole_sensitivities"].filter((pl.col("pole") == pole) & (pl.col("element") == 7))
    h = 1e-4
    f = {}
    for sign in (+1, -1):
        d = {"station": [{"elements": [7], "gj_scale": 1 + sign * h}]}
        r = rotorsweep.analyze("bo105", SPEED, d, methods=None, analysis={"through": "hq"})
        f[sign] = (r["poles"].filter((pl.col("label") == LABEL) & (pl.col("imag_rad_s") >= 0)).row(0, named=True),
                   r["hq"].filter(pl.col("axis") == "pitch").row(0, named=True),
                   r["trim"].row(0, named=True))
    checks = [
        (s["d_zeta_rel"][0], (f[1][0]["zeta"] - f[-1][0]["zeta"]) / (2 * h)),
        (s["d_omega_per_rev_rel"][0], (f[1][0]["omega_per_rev"] - f[-1][0]["omega_per_rev"]) / (2 * h)),
        (t["hq_sensitivities"].filter((pl.col("axis") == "pitch") & (pl.col("element") == 7))["d_distance_rel"][0],
         (f[1][1]["distance_level1"] - f[-1][1]["distance_level1"]) / (2 * h)),
        (t["trim_sensitivities"].filter(pl.col("element") == 7)["d_collective_rel"][0],
         np.radians(f[1][2]["collective_deg"] - f[-1][2]["collective_deg"]) / (2 * h)),
    ]
    for analytic, fd in checks:
        assert analytic == pytest.approx(fd, rel=2e-3, abs=1e-9), (analytic, fd)


def test_uniform_derivative_is_the_sum_of_the_element_derivatives():
    """Element 0 (uniform change) against Σ over the 10 elements: the chain rule the
    component uses for a uniform multiplier (an identity of the definitions)."""
    t = rotorsweep.analyze("bo105", SPEED, methods=["total"], sensitivities={"parameters": ["EI_lag"]})
    s = t["pole_sensitivities"].filter(pl.col("label") == LABEL).filter(pl.col("pole") == pl.col("pole").min())
    e0 = s.filter(pl.col("element") == 0)["d_zeta_rel"][0]
    total = s.filter(pl.col("element") > 0)["d_zeta_rel"].sum()
    assert total == pytest.approx(e0, rel=1e-6)


def test_check_partials_total_against_openmdao_fd():
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("rotor", component("total"), promotes=["*"])
    prob.setup(force_alloc_complex=False)
    prob.set_val("gj_out", 1.15)
    prob.set_val("lag_in", 0.9)
    prob.run_model()
    data = prob.check_partials(method="fd", form="central", step=1e-4, step_calc="rel_avg",
                               out_stream=None, compact_print=True)
    worst = 0.0
    for (of, wrt), d in data["rotor"].items():
        fwd = np.asarray(d["J_fwd"]).ravel()[0]
        fd = np.asarray(d["J_fd"]).ravel()[0]
        err = abs(fwd - fd) / max(abs(fd), 1e-3 * max(1.0, abs(prob.get_val(of)[0])))
        print(f"{of:40s} {wrt:8s} analytic {fwd: .6e} fd {fd: .6e} rel {err:.1e}")
        worst = max(worst, err)
    assert worst < 5e-4
    # and OpenMDAO's own assertion at the same tolerance
    from openmdao.utils.assert_utils import assert_check_partials
    assert_check_partials(data, atol=1e-6, rtol=5e-4)
