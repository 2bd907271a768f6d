"""Branch continuity along a design line: every jump of an ADS-33 metric between
neighbouring designs larger than `factor` times its derivative times the step
must be flagged (`smooth = false`) on at least one side.

    python scripts/check_smooth.py out/paper-bo105 [--factor 10] [--method total]

For each configuration, speed and axis the designs are ordered by `gj_scale`
(other scales fixed); the derivative is the `hq_sensitivities` row of the
uniform GJ change (element 0) by `--method` (default `total`: trim and modes
move, as between two re-trimmed designs; falls back to `semi_analytical`),
`d_*_rel` = p·∂/∂p, so the predicted change over a step is
|d_*_rel|·Δs/s with the larger of the two ends. Prints every jump above the
threshold with its flags; exit status 1 if one is unflagged.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import polars as pl

METRICS = {
    "omega_bw_rad_s": "d_omega_bw_rel",
    "omega_180_rad_s": "d_omega_180_rel",
    "tau_p_s": "d_tau_p_rel",
    "distance_level1": "d_distance_rel",
}


def jumps(dataset: Path, factor: float = 10.0, method: str = "total") -> pl.DataFrame:
    """One row per neighbouring pair and metric whose jump exceeds the threshold."""
    b = pl.read_parquet(dataset / "baselines" / "*.parquet").filter(pl.col("status") == "ok")
    keys = ["baseline", "configuration", "speed_kt", "gj_scale", "ei_flap_scale", "ei_lag_scale"]
    hq = pl.read_parquet(dataset / "hq" / "*.parquet").select(
        ["baseline", "axis", "smooth", "near_switch", *METRICS]
    ).join(b.select(keys), on="baseline")
    s = pl.read_parquet(dataset / "hq_sensitivities" / "*.parquet").filter(
        (pl.col("parameter") == "GJ") & (pl.col("element") == 0)
    )
    have = set(s["method"].unique())
    use = method if method in have else "semi_analytical"
    s = s.filter(pl.col("method") == use).select(["baseline", "axis", *METRICS.values()])
    rows = []
    t = hq.join(s, on=["baseline", "axis"], how="left")
    for (_, _, _, _, _), g in t.group_by(
        ["configuration", "speed_kt", "axis", "ei_flap_scale", "ei_lag_scale"]
    ):
        g = g.sort("gj_scale")
        r = g.to_dicts()
        for a, c in zip(r[:-1], r[1:]):
            for m, d in METRICS.items():
                if a[m] is None or c[m] is None:
                    continue
                ds = c["gj_scale"] - a["gj_scale"]
                pred = max(
                    abs(a[d] or 0.0) * ds / a["gj_scale"],
                    abs(c[d] or 0.0) * ds / c["gj_scale"],
                )
                jump = abs(c[m] - a[m])
                if jump > factor * pred:
                    rows.append(
                        dict(
                            configuration=a["configuration"], speed_kt=a["speed_kt"],
                            axis=a["axis"], metric=m, gj_from=a["gj_scale"], gj_to=c["gj_scale"],
                            jump=jump, predicted=pred, method=use,
                            smooth_from=a["smooth"], smooth_to=c["smooth"],
                            switch_from=a["near_switch"], switch_to=c["near_switch"],
                        )
                    )
    return pl.DataFrame(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--factor", type=float, default=10.0)
    ap.add_argument("--method", default="total")
    a = ap.parse_args()
    j = jumps(a.dataset, a.factor, a.method)
    pl.Config.set_tbl_rows(200)
    pl.Config.set_tbl_width_chars(250)
    pl.Config.set_tbl_cols(20)
    if j.is_empty():
        print("no jump above the threshold")
        return 0
    print(j)
    bad = j.filter(pl.col("smooth_from") & pl.col("smooth_to"))
    print(f"{len(j)} jumps above {a.factor}× derivative × step; {len(bad)} unflagged on both sides")
    return 1 if len(bad) else 0


if __name__ == "__main__":
    sys.exit(main())
