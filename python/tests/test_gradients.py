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
           trim_output("collective_deg", SPEED), trim_output("longitudinal_cyclic_deg", SPEED),
           trim_output("power_kw", SPEED)]


def component(gradient):
    return RotorsweepComponent(config="bo105", speeds_kt=[SPEED], design_vars=DVS, outputs=OUTPUTS,
                               gradient=gradient)


def test_total_sensitivities_match_central_differences_of_reanalyses():
    """Element 7's GJ: the `total` row of the tables against (f(p+h) − f(p−h))/2h of
    two re-trimmed analyses with the element's GJ scaled by 1 ± 1e-4 (ζ, ω, D,
    θ0 and the shaft power)."""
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
        # the shaft power: W per unit relative change against the trim table's kW
        (t["trim_sensitivities"].filter(pl.col("element") == 7)["d_power_w_rel"][0],
         1e3 * (f[1][2]["power_kw"] - f[-1][2]["power_kw"]) / (2 * h)),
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


def test_the_component_asks_for_the_pairs_its_variables_use():
    """The spec's [sensitivities] of the component: the variables' properties on
    the elements they touch, never element 0; a uniform multiplier needs all."""
    def request(dvs):
        c = RotorsweepComponent(config="bo105", speeds_kt=[SPEED], design_vars=dvs,
                                outputs=OUTPUTS[:1], gradient="total")
        prob = om.Problem(reports=False)
        prob.model.add_subsystem("rotor", c)
        prob.setup()
        spec = c._specs({d["name"]: 1.0 for d in dvs})[0]
        return spec["sensitivities"], c.sensitivity_pairs()

    # contiguous elements: one span each (a uniform multiplier: the whole blade)
    sens, pairs = request(DVS)
    assert sens["parameters"] == ["GJ", "EI_lag"] and sens["elements"] == ["1-5", "6-10"]
    assert sens["methods"] == ["total"] and pairs == (2, 4)
    sens, pairs = request([design_variable("gj", "GJ", [3, 4]), design_variable("flap", "EI_flap", [3, 4])])
    assert sens["parameters"] == ["GJ", "EI_flap"] and sens["elements"] == ["3-4"] and pairs == (2, 2)
    sens, pairs = request([design_variable("gj", "GJ"), design_variable("gj_tip", "GJ", [9, 10])])
    assert sens["parameters"] == ["GJ"] and sens["elements"] == ["1-10", "9-10"] and pairs == (2, 2)
    # elements that are not contiguous: each element
    sens, pairs = request([design_variable("gj", "GJ", [2, 5]), design_variable("gj_one", "GJ", [7])])
    assert sens["elements"] == [2, 5, 7] and pairs == (3, 3)
    with pytest.raises(rotorsweep.RotorsweepError, match=r"elements \[11\] are outside the blade of `bo105`"):
        request([design_variable("gj", "GJ", [10, 11])])


def test_check_partials_total_against_openmdao_fd():
    """Every partial of the component against OpenMDAO's central differences
    (relative step 1e-4) at gj_out = 1.15, lag_in = 0.9: within 5e-4 relative,
    the shaft power within the 2 % the library states for its power derivative
    (docs/total-sensitivities.md). At this design the power is near its minimum in
    gj_out (p·dP/dp −0.41 W against −82 W at the nominal design) and the library's
    value differs from the differences by 2.3e-3 W, 1e-8 of the power: 0.6 %."""
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("rotor", component("total"), promotes=["*"])
    prob.setup(force_alloc_complex=False)
    prob.set_val("gj_out", 1.15)
    prob.set_val("lag_in", 0.9)
    prob.run_model()
    data = prob.check_partials(method="fd", form="central", step=1e-4, step_calc="rel_avg",
                               out_stream=None, compact_print=True)
    bad = []
    for (of, wrt), d in data["rotor"].items():
        fwd = np.asarray(d["J_fwd"]).ravel()[0]
        fd = np.asarray(d["J_fd"]).ravel()[0]
        if of.startswith("power_kw"):  # relative to the derivative itself, no floor
            err, tol = abs(fwd - fd) / abs(fd), 2e-2
        else:
            err, tol = abs(fwd - fd) / max(abs(fd), 1e-3 * max(1.0, abs(prob.get_val(of)[0]))), 5e-4
        print(f"{of:40s} {wrt:8s} analytic {fwd: .6e} fd {fd: .6e} rel {err:.1e}")
        if err >= tol:
            bad.append((of, wrt, fwd, fd, err))
    assert not bad, bad
    # and OpenMDAO's own assertion at the same tolerance (the power aside)
    from openmdao.utils.assert_utils import assert_check_partials
    strict = {"rotor": {k: v for k, v in data["rotor"].items() if not k[0].startswith("power_kw")}}
    assert_check_partials(strict, atol=1e-6, rtol=5e-4)


def test_an_output_only_reported_is_not_differentiated():
    """``partials=False``: the output is computed, its derivatives neither
    declared nor asked of the library (the request of its speed leaves it
    out), so OpenMDAO's totals of it are zero while the others' are not."""
    outputs = [pole_output("zeta", SPEED, LABEL) | {"name": "zeta"},
               hq_output("distance_level1", SPEED, "roll") | {"name": "d_roll", "partials": False}]
    c = RotorsweepComponent(config="bo105", speeds_kt=[SPEED], design_vars=DVS, outputs=outputs,
                            gradient="total")
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("rotor", c, promotes=["*"])
    prob.setup()
    assert c.output_request(SPEED) == [LABEL]
    prob.run_model()
    assert np.isfinite(prob.get_val("d_roll")[0])
    totals = prob.compute_totals(of=["zeta", "d_roll"], wrt=[d["name"] for d in DVS])
    for d in DVS:
        assert totals["d_roll", d["name"]][0, 0] == 0.0
        assert totals["zeta", d["name"]][0, 0] != 0.0
