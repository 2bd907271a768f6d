"""rotorsweep from Python: analyse a rotor design and get back the sweep's tables.

The analysis is the library's, not a re-implementation: :func:`analyze` writes the
arguments as a sweep spec (the keys of a TOML spec, see ``docs/interface.md``),
validates it with rotorsweep's own reader and runs it through the sweep's
in-memory entry point, so the tables equal those ``rotorsweep run`` writes for the
same spec, column for column (the timing columns of ``baselines`` aside). Tables
come back as polars DataFrames keyed by the dataset's table names, with the
Parquet tables' column names, types and units (``table_units``).

>>> import rotorsweep
>>> t = rotorsweep.analyze("bo105", 80.0, design={"gj_scale": 1.1})
>>> t["poles"].select("label", "zeta").head()
"""
from __future__ import annotations

import io
from typing import Any, Iterable, Mapping, Sequence

import polars as pl

from . import _native
from ._native import RotorsweepError, blade_elements, shipped_configurations

__version__ = _native.__version__

__all__ = [
    "RotorsweepError",
    "analyze",
    "analyze_many",
    "blade_elements",
    "build_spec",
    "linear_model",
    "shipped_configurations",
    "spec_toml",
]

_SCALES = ("gj_scale", "ei_flap_scale", "ei_lag_scale")


def _as_list(x: Any) -> list:
    if isinstance(x, (list, tuple)):
        return list(x)
    if hasattr(x, "tolist"):  # numpy arrays and scalars
        x = x.tolist()
        return x if isinstance(x, list) else [x]
    return [x]


def _design(design: Mapping[str, Any] | None) -> dict:
    """The spec's ``[design]`` of a design dict: scalars become one-value lists
    (a list is a grid dimension, as in a spec)."""
    if design is None:
        return {}
    if not isinstance(design, Mapping):
        raise TypeError(f"design must be a dict of the spec's design keys, got {type(design).__name__}")
    out: dict = {}
    for key, value in design.items():
        if key in _SCALES:
            out[key] = [float(v) for v in _as_list(value)]
        elif key == "station":
            blocks = []
            for block in _as_list(value):
                if not isinstance(block, Mapping):
                    raise TypeError(f"design.station: each block must be a dict, got {type(block).__name__}")
                b = {}
                for k, v in block.items():
                    if k in _SCALES:
                        b[k] = [float(x) for x in _as_list(v)]
                    elif k == "elements":
                        b[k] = [int(e) for e in _as_list(v)]
                    else:
                        b[k] = v  # unknown keys: the spec reader names them
                blocks.append(b)
            out[key] = blocks
        else:
            out[key] = value
    return out


def build_spec(
    config: str,
    speed_kt: float | Sequence[float],
    design: Mapping[str, Any] | None = None,
    methods: Sequence[str] | None = ("total",),
    *,
    analysis: Mapping[str, Any] | None = None,
    sensitivities: Mapping[str, Any] | None = None,
    hq: Mapping[str, Any] | None = None,
    name: str = "analyze",
    stability: str | None = None,
    outputs: Sequence[str] | None = None,
) -> dict:
    """The sweep spec (as a dict of TOML keys) of one configuration, its speeds and
    one design. ``config`` is a shipped name (``shipped_configurations()``) or a
    path to a configuration TOML (relative paths from the working directory).
    ``stability`` is ``[analysis] stability`` (``"averaged"``, ``"floquet"`` or
    ``"both"``; ``None`` keeps ``analysis``'s or the default, averaged).
    ``outputs`` is ``[sensitivities] outputs``: the derivatives wanted (pole
    labels with ``*`` globs, ``"hq"``, ``"hq.pitch"``, ``"hq.roll"``, ``"trim"``,
    ``"power"``; ``None``: all), which the total method's cost follows."""
    spec: dict = {
        "name": name,
        "configurations": [str(config)],
        "speeds_kt": [float(v) for v in _as_list(speed_kt)],
    }
    d = _design(design)
    if d:
        spec["design"] = d
    a = dict(analysis or {})
    if stability is not None:
        a["stability"] = str(stability)
    if a:
        spec["analysis"] = a
    s = dict(sensitivities or {})
    if methods is not None:
        s.setdefault("methods", list(methods))
    if outputs is not None:
        s["outputs"] = [str(o) for o in outputs]
    if s:
        spec["sensitivities"] = s
    if hq:
        spec["hq"] = dict(hq)
    return spec


def spec_toml(spec: Mapping[str, Any]) -> str:
    """The TOML text of a spec dict: what ``rotorsweep run`` would read."""
    return _native.spec_toml(dict(spec))


def _frames(tables) -> dict[str, pl.DataFrame]:
    return {name: pl.read_ipc_stream(io.BytesIO(data)) for name, data in tables}


def analyze(
    config: str,
    speed_kt: float | Sequence[float],
    design: Mapping[str, Any] | None = None,
    methods: Sequence[str] | None = ("total",),
    *,
    analysis: Mapping[str, Any] | None = None,
    sensitivities: Mapping[str, Any] | None = None,
    hq: Mapping[str, Any] | None = None,
    spec: Mapping[str, Any] | None = None,
    stability: str | None = None,
    outputs: Sequence[str] | None = None,
) -> dict[str, pl.DataFrame]:
    """Analyses ``config`` at ``speed_kt`` with ``design`` applied and returns the
    sweep's tables as polars DataFrames keyed by table name (``modes``, ``trim``,
    ``poles``, ``hq``, ``pole_sensitivities``, ``hq_sensitivities``,
    ``trim_sensitivities`` with ``total``, ``extrapolated_poles`` when asked for,
    ``baselines``).

    ``design`` takes the spec's design keys: ``{"gj_scale": 1.1, "station":
    [{"elements": [3, 4], "gj_scale": 0.9}]}``. ``methods`` are the
    ``[sensitivities] methods``; ``analysis``, ``sensitivities`` and ``hq`` the
    spec's sections; ``stability="floquet"`` or ``"both"`` adds the Floquet
    exponents of the periodic model to ``poles`` (column ``stability``) and their
    finite-difference sensitivities. ``outputs`` restricts the sensitivities to
    the derivatives wanted (see :func:`build_spec`). ``spec`` (a whole spec dict, e.g. from :func:`build_spec`)
    replaces the other arguments. A failing baseline is a ``baselines`` row with
    its status and message (as in a dataset); bad input raises
    :class:`RotorsweepError` with the reader's located message.
    """
    if spec is None:
        spec = build_spec(config, speed_kt, design, methods, analysis=analysis,
                          sensitivities=sensitivities, hq=hq, stability=stability, outputs=outputs)
    return _frames(_native.analyze_spec(dict(spec)))


def analyze_many(
    config: str,
    speed_kt: float | Sequence[float],
    designs: Iterable[Mapping[str, Any] | None],
    methods: Sequence[str] | None = ("total",),
    *,
    analysis: Mapping[str, Any] | None = None,
    sensitivities: Mapping[str, Any] | None = None,
    hq: Mapping[str, Any] | None = None,
    threads: int = 0,
    stability: str | None = None,
    outputs: Sequence[str] | None = None,
) -> list[dict[str, pl.DataFrame]]:
    """:func:`analyze` of every design of ``designs``, run in parallel on the rayon
    pool (``threads`` workers, 0 = all cores; a pool of each size is kept for the
    next call) with the GIL released; one dict of tables per design, in order."""
    specs = [build_spec(config, speed_kt, d, methods, analysis=analysis,
                        sensitivities=sensitivities, hq=hq, stability=stability, outputs=outputs)
             for d in designs]
    return [_frames(t) for t in _native.analyze_specs(specs, threads=threads)]


def analyze_specs(specs: Sequence[Mapping[str, Any]], threads: int = 0) -> list[dict[str, pl.DataFrame]]:
    """Several whole spec dicts (see :func:`build_spec`) in parallel."""
    return [_frames(t) for t in _native.analyze_specs([dict(s) for s in specs], threads=threads)]


def linear_model(
    config: str,
    speed_kt: float,
    design: Mapping[str, Any] | None = None,
    *,
    analysis: Mapping[str, Any] | None = None,
) -> dict:
    """The multiblade linear model ẋ = A x + B u of the design (the model whose
    eigenvalues are its ``poles``): ``{"A", "B", "states", "controls"}`` with A and B
    numpy arrays (SI units: rad, m, s)."""
    import numpy as np

    spec = build_spec(config, speed_kt, design, None, analysis=analysis)
    models = _native.linear_model_spec(spec)
    if len(models) != 1:
        raise RotorsweepError(f"linear_model takes one speed and one design, got {len(models)} baselines")
    a, b, states, controls = models[0]
    n, m = len(states), len(controls)
    return {
        "A": np.asarray(a, dtype=np.float64).reshape(n, n),
        "B": np.asarray(b, dtype=np.float64).reshape(n, m),
        "states": list(states),
        "controls": list(controls),
    }
