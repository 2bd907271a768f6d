"""An OpenMDAO component around :func:`rotorsweep.analyze`.

Design variables are multipliers of the blade's torsion (GJ), flap (EI_flap) and
lag (EI_lag) stiffness, uniform along the span or on a group of elements (the
spec's ``design.gj_scale`` … and ``design.station`` blocks). Outputs are pole
damping ratios and frequencies by label, ADS-33 metrics by axis and trim
quantities (the shaft power included), at one or more speeds. ``compute_partials`` comes from rotorsweep's
sensitivities by the chain rule: with an element's property
p_e = p0_e · u · s_b (u uniform, s_b its group's multiplier) and the tables'
per-unit-relative-change derivatives g_e = p_e ∂f/∂p_e,

    ∂f/∂u = Σ_e g_e / u,        ∂f/∂s_b = Σ_{e in b} g_e / s_b.

The sums are what a span row of the tables is (``[sensitivities] elements``
entry ``"a-b"``: the same relative change on elements a…b), so the component
asks for one span per variable whose elements are contiguous (the whole blade
for a uniform one): one direction of the total method per variable rather
than one per element. ``compute`` runs the analysis only (to the hq step);
the sensitivities are computed when ``compute_partials`` asks for them, so
the optimizer's line-search points cost an analysis each.

``gradient`` chooses where the derivatives come from: ``"total"`` (the trim and
the blade modes move with the design), ``"semi_analytical"`` (trim and modes
frozen: the paper's derivatives; trim outputs then have zero derivatives, which
is what freezing the trim means) or ``"fd"`` (OpenMDAO's own finite differences
of analyses that stop at the hq step).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import openmdao.api as om
import polars as pl

from . import RotorsweepError, analyze_specs, blade_elements, build_spec

PARAMETERS = {"GJ": "gj_scale", "EI_flap": "ei_flap_scale", "EI_lag": "ei_lag_scale"}

# output quantity -> (table, value column, derivative column of its sensitivity
# table, factor from the derivative column's unit to the value's)
POLE_QUANTITIES = {
    "zeta": ("zeta", "d_zeta_rel", 1.0),
    "omega_per_rev": ("omega_per_rev", "d_omega_per_rev_rel", 1.0),
    "real_rad_s": ("real_rad_s", "d_real_rel", 1.0),
    "imag_rad_s": ("imag_rad_s", "d_imag_rel", 1.0),
}
HQ_QUANTITIES = {
    "distance_level1": ("distance_level1", "d_distance_rel", 1.0),
    "omega_bw_rad_s": ("omega_bw_rad_s", "d_omega_bw_rel", 1.0),
    "omega_bw_phase_rad_s": ("omega_bw_phase_rad_s", "d_omega_bw_phase_rel", 1.0),
    "omega_bw_gain_rad_s": ("omega_bw_gain_rad_s", "d_omega_bw_gain_rel", 1.0),
    "omega_180_rad_s": ("omega_180_rad_s", "d_omega_180_rel", 1.0),
    "tau_p_s": ("tau_p_s", "d_tau_p_rel", 1.0),
}
DEG = 180.0 / math.pi
TRIM_QUANTITIES = {
    "collective_deg": ("collective_deg", "d_collective_rel", DEG),
    "lateral_cyclic_deg": ("lateral_cyclic_deg", "d_lateral_cyclic_rel", DEG),
    "longitudinal_cyclic_deg": ("longitudinal_cyclic_deg", "d_longitudinal_cyclic_rel", DEG),
    "tail_rotor_collective_deg": ("tail_rotor_collective_deg", "d_tail_rotor_collective_rel", DEG),
    "pitch_deg": ("pitch_deg", "d_pitch_rel", DEG),
    "roll_deg": ("roll_deg", "d_roll_rel", DEG),
    "lambda0": ("lambda0", "d_lambda0_rel", 1.0),
    "lambda_s": ("lambda_s", "d_lambda_s_rel", 1.0),
    "lambda_c": ("lambda_c", "d_lambda_c_rel", 1.0),
    # main- plus tail-rotor shaft power: the trim table's kW, its derivative
    # column's W (the total method's dP/dp, the modal basis' change included)
    "power_kw": ("power_kw", "d_power_w_rel", 1e-3),
}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


def pole_output(quantity: str, speed_kt: float, label: str) -> dict:
    """An output: ``quantity`` (zeta, omega_per_rev, …) of the pole ``label`` at
    ``speed_kt``."""
    return {"table": "poles", "quantity": quantity, "speed_kt": float(speed_kt), "label": label}


def hq_output(quantity: str, speed_kt: float, axis: str) -> dict:
    """An output: ADS-33 ``quantity`` (distance_level1, omega_bw_rad_s, tau_p_s, …)
    of ``axis`` (pitch, roll) at ``speed_kt``."""
    return {"table": "hq", "quantity": quantity, "speed_kt": float(speed_kt), "axis": axis}


def trim_output(quantity: str, speed_kt: float) -> dict:
    """An output: trim ``quantity`` (collective_deg, power_kw, …) at ``speed_kt``."""
    return {"table": "trim", "quantity": quantity, "speed_kt": float(speed_kt)}


def design_variable(name: str, parameter: str, elements: Sequence[int] | None = None) -> dict:
    """A design variable ``name``: the multiplier of ``parameter`` (GJ, EI_flap,
    EI_lag) on ``elements`` (1-based, 1 at the root), or uniform along the span
    when ``elements`` is None."""
    return {"name": name, "parameter": parameter,
            "elements": None if elements is None else [int(e) for e in elements]}


@dataclass
class _Output:
    name: str
    table: str
    quantity: str
    speed_kt: float
    key: str | None  # label or axis
    value_col: str = ""
    deriv_col: str = ""
    factor: float = 1.0
    partials: bool = True


@dataclass
class _Result:
    values: dict = field(default_factory=dict)
    partials: dict = field(default_factory=dict)  # (output, dv) -> float
    with_partials: bool = False  # whether `partials` was computed


class RotorsweepComponent(om.ExplicitComponent):
    """rotorsweep as an OpenMDAO explicit component (see the module's doc).

    Options: ``config`` (shipped name or path), ``speeds_kt``, ``design_vars``
    (:func:`design_variable` dicts), ``outputs`` (:func:`pole_output`,
    :func:`hq_output`, :func:`trim_output` dicts, each with an optional ``name``
    and ``partials``: False for an output only reported, whose derivatives are
    then neither declared nor computed),
    ``gradient`` (``total``, ``semi_analytical`` or ``fd``), ``analysis`` and
    ``hq`` (spec sections), ``threads`` (the speeds run in parallel; 0 = all
    cores), ``fd_step`` (relative step of the ``fd`` gradient).

    Counters: ``analyses`` (rotorsweep baselines run) and ``evaluations``
    (distinct designs analysed).
    """

    def initialize(self):
        self.options.declare("config", types=str)
        self.options.declare("speeds_kt", types=(list, tuple))
        self.options.declare("design_vars", types=list)
        self.options.declare("outputs", types=list)
        self.options.declare("gradient", default="total", values=["total", "semi_analytical", "fd"])
        self.options.declare("analysis", default=None, types=(dict, type(None)), allow_none=True)
        self.options.declare("hq", default=None, types=(dict, type(None)), allow_none=True)
        self.options.declare("threads", default=0, types=int)
        self.options.declare("fd_step", default=1e-4, types=float,
                             desc="relative step of OpenMDAO's finite differences (gradient='fd')")
        self.analyses = 0
        self.evaluations = 0
        self.history: list[dict] = []
        self._cache: dict[bytes, _Result] = {}

    # -- setup -----------------------------------------------------------------
    def setup(self):
        dvs = self.options["design_vars"]
        names = [d["name"] for d in dvs]
        if len(set(names)) != len(names):
            raise RotorsweepError(f"design_vars: names must be distinct, got {names}")
        groups: dict[tuple, list] = {}
        for d in dvs:
            if d["parameter"] not in PARAMETERS:
                raise RotorsweepError(
                    f"design_vars `{d['name']}`: parameter must be one of {list(PARAMETERS)}, got {d['parameter']!r}")
            key = None if d["elements"] is None else tuple(d["elements"])
            groups.setdefault(key, [])
            if d["parameter"] in groups[key]:
                raise RotorsweepError(
                    f"design_vars `{d['name']}`: a second multiplier of {d['parameter']} on the same elements")
            groups[key].append(d["parameter"])
        blocks = [k for k in groups if k is not None]
        for i, a in enumerate(blocks):
            for b in blocks[:i]:
                if set(a) & set(b):
                    raise RotorsweepError(
                        f"design_vars: element groups {list(a)} and {list(b)} overlap; use identical or disjoint groups")
        self._blocks = blocks
        self._dvs = dvs
        self._n_elements = blade_elements(self.options["config"])
        for d in dvs:
            bad = [e for e in d["elements"] or [] if not 1 <= e <= self._n_elements]
            if bad:
                raise RotorsweepError(
                    f"design_vars `{d['name']}`: elements {bad} are outside the blade of "
                    f"`{self.options['config']}` (elements are 1…{self._n_elements}, 1 at the root)")
        for d in dvs:
            self.add_input(d["name"], val=1.0, desc=f"multiplier of {d['parameter']} on "
                           f"{'every element' if d['elements'] is None else 'elements ' + str(d['elements'])}")
        self._outs: list[_Output] = []
        for o in self.options["outputs"]:
            table, q = o["table"], o["quantity"]
            catalogue = {"poles": POLE_QUANTITIES, "hq": HQ_QUANTITIES, "trim": TRIM_QUANTITIES}[table]
            if q not in catalogue:
                raise RotorsweepError(f"outputs: {table} quantity must be one of {list(catalogue)}, got {q!r}")
            key = o.get("label") if table == "poles" else o.get("axis") if table == "hq" else None
            name = o.get("name") or _slug(f"{q}_{o['speed_kt']:g}kt" + (f"_{key}" if key else ""))
            v, dcol, f = catalogue[q]
            self._outs.append(_Output(name, table, q, float(o["speed_kt"]), key, v, dcol, f,
                                      bool(o.get("partials", True))))
            self.add_output(name, val=0.0)
        differentiated = [o.name for o in self._outs if o.partials]
        if differentiated and self.options["gradient"] == "fd":
            self.declare_partials(differentiated, "*", method="fd", step=self.options["fd_step"],
                                  step_calc="rel_avg", form="forward")
        elif differentiated:
            self.declare_partials(differentiated, "*")

    # -- the analysis ----------------------------------------------------------
    def design(self, x: Mapping[str, float]) -> dict:
        """The spec design dict of design-variable values ``x`` (by name)."""
        design: dict = {}
        stations: dict[tuple, dict] = {}
        for d in self._dvs:
            key = PARAMETERS[d["parameter"]]
            value = float(x[d["name"]])
            if d["elements"] is None:
                design[key] = value
            else:
                stations.setdefault(tuple(d["elements"]), {"elements": list(d["elements"])})[key] = value
        if stations:
            design["station"] = [stations[b] for b in self._blocks]
        return design

    def _specs(self, x: Mapping[str, float], partials: bool = True) -> list[dict]:
        """The specs of one design: with the sensitivities when ``partials``."""
        grad = self.options["gradient"]
        analysis = dict(self.options["analysis"] or {})
        sens = None
        methods = None
        if grad == "fd" or not partials:
            analysis["through"] = "hq"
        else:
            methods = [grad]
            sens = self.sensitivity_request()
        specs = []
        for v in self.options["speeds_kt"]:
            s = None
            if sens is not None:
                # only this speed's outputs: the total method's cost follows them
                s = dict(sens, outputs=self.output_request(float(v)))
            specs.append(build_spec(self.options["config"], v, self.design(x), methods, analysis=analysis,
                                    sensitivities=s, hq=self.options["hq"]))
        return specs

    def output_request(self, speed_kt: float) -> list[str]:
        """``[sensitivities] outputs`` of one speed: the labels of its pole
        outputs, ``hq.<axis>.<metric>`` of its metric outputs (the metric
        alone: on the adjoint route one functional, not one pass per plan
        frequency), ``trim`` for its trim outputs (or ``trim`` alone if it has
        none, the request being non-empty)."""
        request: list[str] = []
        for o in self._outs:
            if o.speed_kt != speed_kt or not o.partials:
                continue
            metric = o.deriv_col.removeprefix("d_").removesuffix("_rel")
            key = {"poles": o.key, "hq": f"hq.{o.key}.{metric}"}.get(o.table, "trim")
            if key not in request:
                request.append(key)
        return request or ["trim"]

    def _entries(self, d: dict) -> list[tuple[int, int]]:
        """The (first, last) element spans a design variable's derivative sums:
        one span of its elements when they are contiguous (the whole blade for a
        uniform multiplier), else each of its elements."""
        elements = sorted(d["elements"]) if d["elements"] is not None else list(range(1, self._n_elements + 1))
        if elements == list(range(elements[0], elements[-1] + 1)):
            return [(elements[0], elements[-1])]
        return [(e, e) for e in elements]

    def _needed(self) -> dict[str, set]:
        """The spans (first, last) whose derivatives each property's design
        variables use (``_entries``)."""
        need: dict[str, set] = {}
        for d in self._dvs:
            need.setdefault(d["parameter"], set()).update(self._entries(d))
        return need

    def sensitivity_request(self) -> dict:
        """The spec's ``[sensitivities] parameters`` and ``elements``: the design
        variables' properties on the spans (``"a-b"``) or elements they use,
        never element 0 (the constant increment along the span, which no
        multiplier is). The spec asks for every pair of a parameter and an
        entry, so properties on different groups also get each other's
        (``sensitivity_pairs``)."""
        need = self._needed()
        entries = sorted(set().union(*need.values()))
        return {"parameters": [p for p in PARAMETERS if p in need],
                "elements": [a if a == b else f"{a}-{b}" for a, b in entries]}

    def sensitivity_pairs(self) -> tuple[int, int]:
        """(used, requested) (parameter, element or span) pairs of one baseline."""
        r = self.sensitivity_request()
        return sum(len(v) for v in self._needed().values()), len(r["parameters"]) * len(r["elements"])

    def evaluate(self, x: Mapping[str, float], partials: bool = True) -> _Result:
        """Outputs, and partials when ``partials`` (never for gradient='fd'), at
        design-variable values ``x``."""
        partials = partials and self.options["gradient"] != "fd"
        xs = np.array([float(x[d["name"]]) for d in self._dvs])
        key = xs.tobytes()
        cached = self._cache.get(key)
        if cached is not None and (cached.with_partials or not partials):
            return cached
        specs = self._specs(x, partials)
        tables = analyze_specs(specs, threads=self.options["threads"])
        self.analyses += len(specs)
        if cached is None:
            self.evaluations += 1
        by_speed = dict(zip([float(v) for v in self.options["speeds_kt"]], tables))
        for speed, t in by_speed.items():
            b = t["baselines"]
            bad = b.filter(pl.col("status") != "ok")
            if bad.height:
                raise om.AnalysisError(
                    f"rotorsweep: {self.options['config']} at {speed:g} kt, design {self.design(x)}: "
                    f"{bad['status'][0]}: {bad['message'][0]}")
        r = _Result(with_partials=partials)
        grad = self.options["gradient"]
        for o in self._outs:
            t = by_speed[o.speed_kt]
            row = self._row(t, o)
            value = row[o.value_col][0]
            if value is None:
                raise om.AnalysisError(f"rotorsweep: output `{o.name}` is null (see the hq table's status)")
            r.values[o.name] = float(value)
            if not partials or not o.partials:
                continue
            r.partials.update(self._partials(t, o, row, x, grad))
        self._cache = {key: r}  # the last design: compute_partials follows compute
        if cached is None:
            self.history.append({"x": xs.copy(), **r.values})
        return r

    @staticmethod
    def _row(t: dict, o: _Output) -> pl.DataFrame:
        if o.table == "poles":
            row = t["poles"].filter((pl.col("label") == o.key) & (pl.col("imag_rad_s") >= 0.0)).head(1)
            if row.height == 0:
                labels = sorted(set(t["poles"]["label"]))
                raise RotorsweepError(f"outputs: no pole labelled {o.key!r} at {o.speed_kt:g} kt; labels: {labels}")
        elif o.table == "hq":
            row = t["hq"].filter(pl.col("axis") == o.key)
            if row.height == 0:
                raise RotorsweepError(f"outputs: no hq row for axis {o.key!r} at {o.speed_kt:g} kt")
        else:
            row = t["trim"]
        return row

    def _partials(self, t: dict, o: _Output, row: pl.DataFrame, x: Mapping[str, float],
                  method: str) -> dict[tuple[str, str], float]:
        """∂o/∂s of every design variable s: the rows of output ``o`` in its
        sensitivity table, selected once, then each variable's span sum."""
        if o.table == "trim":
            if method == "semi_analytical":
                # the semi-analytical derivatives freeze the trim
                return {(o.name, d["name"]): 0.0 for d in self._dvs}
            s = t["trim_sensitivities"]
        elif o.table == "poles":
            s = t["pole_sensitivities"].filter((pl.col("pole") == row["pole"][0]) & (pl.col("method") == method))
        else:
            s = t["hq_sensitivities"].filter((pl.col("axis") == o.key) & (pl.col("method") == method))
        # (parameter, element, element_last) -> [(row, derivative)], in table order
        rows: dict[tuple, list] = {}
        columns = (s[c].to_list() for c in ("parameter", "element", "element_last", o.deriv_col))
        for i, (p, a, b, g) in enumerate(zip(*columns)):
            rows.setdefault((p, a, b), []).append((i, g))
        partials = {}
        for d in self._dvs:
            spans = self._entries(d)
            found = sorted(e for a, b in spans for e in rows.get((d["parameter"], a, b), []))
            if len(found) != len(spans):
                raise RotorsweepError(f"no {method} sensitivities of `{o.name}` to {d['parameter']}")
            if any(g is None for _, g in found):
                raise om.AnalysisError(f"rotorsweep: a {method} derivative of `{o.name}` is null")
            partials[(o.name, d["name"])] = sum(g for _, g in found) * o.factor / float(x[d["name"]])
        return partials

    # -- OpenMDAO --------------------------------------------------------------
    def _x(self, inputs) -> dict:
        return {d["name"]: float(inputs[d["name"]][0]) for d in self._dvs}

    def compute(self, inputs, outputs):
        r = self.evaluate(self._x(inputs), partials=False)
        for o in self._outs:
            outputs[o.name] = r.values[o.name]

    def compute_partials(self, inputs, partials):
        if self.options["gradient"] == "fd":
            return
        r = self.evaluate(self._x(inputs))
        for (o, d), v in r.partials.items():
            partials[o, d] = v
