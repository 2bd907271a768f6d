#!/usr/bin/env python3
"""CI check of `nightly_report.py --against`: two small datasets of one spec
that differ in one configuration value (the UH-60's pitch inertia I_yy, +10 %,
in a copy of `rotorsweep configs show uh60`; the BO-105 untouched) must give a
diff table holding exactly the values that moved, and nothing else.

    python scripts/check_report_against.py --binary target/release/rotorsweep [--keep DIR]

The expected set is computed here independently of the report's code: with
pandas (not polars), by merging the two datasets' hq, poles, trim, modes and
hq_sensitivities tables on their row keys and applying the report's stated
tolerance |new − old| > atol + rtol·max(|old|, |new|). Checked: the report's
--diff-csv rows equal that set (table, baseline, item, quantity), none
belongs to the BO-105 (its inputs did not change, so its numbers must be
bit-identical), the UH-60 rows are not empty, no UH-60 trim or blade-mode
row appears (the fuselage inertia enters neither), the Level changes in the
page equal those pandas finds, a repeat of the first dataset against itself
has no change at all, the first places of the ranking of influential
elements equal those computed with pandas from the raw sensitivity tables,
the page of the real dataset lists as many `smooth = false` hq rows as the
dataset holds, a copy whose `smooth` column is replaced by a synthetic
pattern lists exactly those rows, and a copy without the column says the
flags are absent. Exit status 0 when all hold, 1 otherwise.
"""
from __future__ import annotations

import argparse
import html
import math
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
RTOL, ATOL = 1e-6, 1e-9
SPEC = """name = "against-check"
configurations = ["bo105", "uh60.toml"]
speeds_kt = [0, 80]

[design]
gj_scale = [0.9, 1.1]

[[design.station]]
elements = [8, 9, 10]
gj_scale = [0.8, 1.25]

[hq]
axes = ["pitch", "roll"]
"""


def read(ds: Path, table: str) -> pd.DataFrame:
    df = pd.read_parquet(ds / table)
    ok = pd.read_parquet(ds / "baselines")
    ok = set(ok.loc[ok["status"] == "ok", "baseline_key"])
    return df[df["baseline_key"].isin(ok)]


def upper_poles(df: pd.DataFrame) -> pd.DataFrame:
    """One row per pole of the upper half plane; a label that several hold is
    numbered ` [k]` by descending Im, then ascending Re (the report's rule)."""
    df = df[df["imag_rad_s"] >= 0].sort_values(["baseline_key", "label", "imag_rad_s", "real_rad_s"],
                                               ascending=[True, True, False, True], kind="stable").copy()
    k = df.groupby(["baseline_key", "label"]).cumcount() + 1
    df["label"] = [lab if i == 1 else f"{lab} [{i}]" for lab, i in zip(df["label"], k)]
    return df


def expected(new: Path, old: Path) -> set[tuple]:
    spec = {  # table: (row keys, item column, float columns, label columns)
        "hq": (["baseline_key", "axis"], "axis", ["omega_bw_rad_s", "omega_bw_phase_rad_s", "omega_bw_gain_rad_s",
                                                   "omega_180_rad_s", "tau_p_s", "distance_level1"],
               ["limited_by", "phase_fit", "status"]),
        "poles": (["baseline_key", "label"], "label", ["real_rad_s", "imag_rad_s"], []),
        "trim": (["baseline_key"], None, None, []),
        "modes": (["baseline_key", "mode"], "mode", ["frequency_per_rev"], ["kind"]),
        "hq_sensitivities": (["baseline_key", "axis", "parameter", "element", "method"], "item",
                             ["d_omega_bw_rel", "d_tau_p_rel", "d_distance_rel"], []),
    }
    out = set()
    for table, (keys, item, floats, labels) in spec.items():
        a, b = read(new, table), read(old, table)
        if table == "hq" and "smooth" in a.columns and "smooth" in b.columns:
            labels = labels + ["smooth"]  # the fragility flag is compared as a label
        if table == "poles":
            a, b = upper_poles(a), upper_poles(b)
        if table == "trim":
            floats = [c for c in a.columns if a[c].dtype == "float64" and not c.endswith("_scale")
                      and c != "speed_kt"]
        if table == "hq_sensitivities":
            for df in (a, b):
                df["item"] = (df["axis"] + " " + df["parameter"] + " e" + df["element"].astype(str) + " "
                              + df["method"])
        m = a.merge(b, on=keys, suffixes=("", "__old"), how="inner")
        for c in floats:
            for _, r in m.iterrows():
                x, y = r[c], r[c + "__old"]
                xn, yn = pd.isna(x), pd.isna(y)
                if xn and yn:
                    continue
                if xn != yn or abs(x - y) > ATOL + RTOL * max(abs(x), abs(y)):
                    out.add((table, r["baseline_key"], "" if item is None else str(r[item]), c))
        for c in labels:
            for _, r in m.iterrows():
                x, y = r[c], r[c + "__old"]
                if not (pd.isna(x) and pd.isna(y)) and x != y:
                    out.add((table, r["baseline_key"], "" if item is None else str(r[item]), c))
        if table == "poles":
            ka, kb = set(zip(a["baseline_key"], a["label"])), set(zip(b["baseline_key"], b["label"]))
            out |= {("poles", k, lab, "pole label added") for k, lab in ka - kb}
            out |= {("poles", k, lab, "pole label removed") for k, lab in kb - ka}
    return out


def level_changes(new: Path, old: Path) -> set[tuple]:
    a, b = read(new, "hq"), read(old, "hq")
    m = a.merge(b, on=["baseline_key", "axis"], suffixes=("", "__old"))
    ch = m[~((m["level"] == m["level__old"]) | (m["level"].isna() & m["level__old"].isna()))]
    return set(zip(ch["baseline_key"], ch["axis"]))


def with_smooth(src: Path, dst: Path, keep: bool = True) -> int:
    """A copy of dataset src whose `hq` and `hq_sensitivities` carry a
    synthetic boolean `smooth` column (the fragility flag of issue 15, replaced
    when the build wrote one: false on the pitch rows of every third baseline),
    or, with keep=False, no `smooth` column at all. Returns the number of hq
    rows flagged false."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    shutil.copytree(src, dst)
    flagged = 0
    for table in ("hq", "hq_sensitivities"):
        for part in sorted((dst / table).glob("*.parquet")):
            t = pq.read_table(part)
            metadata = pq.read_schema(part).metadata
            if "smooth" in t.column_names:
                t = t.drop_columns(["smooth"])
            if keep:
                smooth = [not (b % 3 == 0 and a == "pitch")
                          for b, a in zip(t["baseline"].to_pylist(), t["axis"].to_pylist())]
                if table == "hq":
                    flagged += smooth.count(False)
                t = t.append_column(pa.field("smooth", pa.bool_()), pa.array(smooth, pa.bool_()))
            pq.write_table(t.replace_schema_metadata(metadata), part)
    return flagged


def ranking_rank1(ds: Path) -> dict[tuple, tuple]:
    """(configuration, output title) → (parameter, element) of the largest
    |median over designs of p·∂y/∂p| at any speed, from the raw tables (hq
    rows flagged `smooth = false` left out, as the report states)."""
    hs = read(ds, "hq_sensitivities")
    hs = hs[(hs["method"] == "semi_analytical") & (hs["element"] > 0)]
    if "smooth" in hs.columns:  # the report ranks only derivatives of smooth metrics
        hs = hs[hs["smooth"].astype(bool)]
    out = {}
    for col, name in (("d_omega_bw_rel", "ω_BW"), ("d_tau_p_rel", "τp"), ("d_distance_rel", "D")):
        med = hs.groupby(["configuration", "axis", "speed_kt", "parameter", "element"])[col].median().abs()
        for (cfg, axis), g in med.groupby(level=["configuration", "axis"]):
            k = g.idxmax()
            out[(cfg, f"{name} {axis}")] = (k[3], k[4])
    poles = read(ds, "poles")
    rotor = poles[poles["label"].str.startswith("rotor.") & (poles["imag_rad_s"] >= 0)]
    least = rotor.sort_values(["baseline_key", "zeta", "pole"]).groupby("baseline_key").head(1)
    ps = read(ds, "pole_sensitivities")
    ps = ps[(ps["method"] == "semi_analytical") & (ps["element"] > 0)]
    ps = ps.merge(least[["baseline_key", "pole"]], on=["baseline_key", "pole"])
    med = ps.groupby(["configuration", "speed_kt", "parameter", "element"])["d_zeta_rel"].median().abs()
    for cfg, g in med.groupby(level="configuration"):
        k = g.idxmax()
        out[(cfg, "ζ of the least-damped rotor mode")] = (k[2], k[3])
    return out


def page_rank1(page: str) -> dict[tuple, tuple]:
    sec = page[page.index("id='ranking'"):page.index("id='changes'")]
    out = {}
    for row in re.findall(r"<tr>(.*?)</tr>", sec):
        cells = [html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row)]
        if len(cells) >= 5 and cells[2] == "1":
            out[(cells[0], cells[1])] = (cells[3], int(cells[4]))
    return out


def run(cmd: list) -> None:
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"check_report_against: {' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout}{r.stderr}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--binary", default="rotorsweep", help="rotorsweep binary")
    p.add_argument("--keep", type=Path, help="work in this folder and keep it (default: a temporary one)")
    args = p.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="report-against-"))
    work.mkdir(parents=True, exist_ok=True)
    text = subprocess.run([args.binary, "configs", "show", "uh60"], capture_output=True, text=True,
                          check=True).stdout
    changed, n = re.subn(r"(?m)^iyy_kgm2 = ([0-9.eE+-]+)",
                         lambda m: f"iyy_kgm2 = {float(m.group(1)) * 1.1!r}", text)
    if n != 1:
        sys.exit("check_report_against: no single `iyy_kgm2 = …` line in `configs show uh60`")
    for name, cfg in (("old", text), ("new", changed)):
        (work / name).mkdir(exist_ok=True)
        (work / name / "uh60.toml").write_text(cfg)
        (work / name / "spec.toml").write_text(SPEC)
        run([args.binary, "run", work / name / "spec.toml", "--out", work / name / "out", "--quiet", "--resume"])
    old, new = work / "old" / "out" / "against-check", work / "new" / "out" / "against-check"
    report = [sys.executable, HERE / "nightly_report.py"]
    run(report + [new, "--against", old, "--out", work / "diff.html", "--diff-csv", work / "diff.csv",
                  "--rtol", RTOL, "--atol", ATOL])
    run(report + [old, "--against", old, "--out", work / "same.html", "--diff-csv", work / "same.csv"])
    got = pd.read_csv(work / "diff.csv", keep_default_na=False)
    got_set = set(zip(got["table"], got["baseline_key"], got["item"].astype(str), got["quantity"]))
    want = expected(new, old)
    problems = []
    if got_set != want:
        problems.append(f"diff table differs from the independent comparison: {len(got_set - want)} rows only "
                        f"in the report (e.g. {sorted(got_set - want)[:3]}), {len(want - got_set)} only in the "
                        f"comparison (e.g. {sorted(want - got_set)[:3]})")
    if len(got) != len(got_set):
        problems.append(f"diff table has {len(got) - len(got_set)} duplicate rows")
    bo = [k for k in got_set if k[1].startswith("bo105/")]
    if bo:
        problems.append(f"{len(bo)} BO-105 rows in the diff table (its inputs did not change), e.g. {bo[:3]}")
    uh = {k[0] for k in got_set if k[1].startswith("uh60/")}
    for table in ("hq", "poles"):
        if table not in uh:
            problems.append(f"no UH-60 {table} row in the diff table (I_yy +10 % must move it)")
    # the fuselage inertia enters neither the steady trim nor the blade's modes in vacuum
    for table in ("trim", "modes"):
        if table in uh:
            problems.append(f"UH-60 {table} rows in the diff table: I_yy cannot move them")
    same = pd.read_csv(work / "same.csv")
    if len(same):
        problems.append(f"a dataset against itself has {len(same)} changed values")
    page = (work / "diff.html").read_text()
    lev = level_changes(new, old)
    m = re.search(r"(\d+) Level changes", page)
    if not m or int(m.group(1)) != len(lev):
        problems.append(f"page reports {m.group(1) if m else '?'} Level changes, pandas finds {len(lev)}")
    for key, axis in lev:
        if key not in page:
            problems.append(f"Level change of {key} {axis} not in the page")
    if f"{len(got)} values moved beyond the tolerance" not in page:
        problems.append("the page's count of moved values differs from its CSV")
    print(f"check_report_against: {len(got)} moved values (hq {sum(got['table'] == 'hq')}, poles "
          f"{sum(got['table'] == 'poles')}, trim {sum(got['table'] == 'trim')}, modes {sum(got['table'] == 'modes')}, "
          f"hq_sensitivities {sum(got['table'] == 'hq_sensitivities')}), all UH-60; {len(lev)} Level changes; "
          f"{len(want)} expected by pandas")
    # the ranking's first places against the raw tables
    want_rank, got_rank = ranking_rank1(new), page_rank1(page)
    if want_rank != got_rank:
        bad = {k: (want_rank.get(k), got_rank.get(k)) for k in set(want_rank) | set(got_rank)
               if want_rank.get(k) != got_rank.get(k)}
        problems.append(f"most influential element differs from pandas (pandas, page): {bad}")
    print(f"check_report_against: ranking: {len(got_rank)} first places agree with pandas")
    # the fragility flags: the build's own, counted in the page; absent in a copy, so that
    # page says so; a synthetic pattern in another copy, listed row by row
    hq_new = read(new, "hq")
    if "smooth" in hq_new.columns:
        n_false = int((~hq_new["smooth"].astype(bool)).sum())
        if f"{n_false} of {len(hq_new)} hq rows have" not in page:
            problems.append(f"the page does not say '{n_false} of {len(hq_new)} hq rows have' smooth = false")
    bare_ds = work / "bare" / "against-check"
    shutil.rmtree(work / "bare", ignore_errors=True)
    with_smooth(new, bare_ds, keep=False)
    run(report + [bare_ds, "--out", work / "bare.html"])
    if "fragility flags not in this dataset" not in (work / "bare.html").read_text():
        problems.append("a dataset without `smooth` does not say 'fragility flags not in this dataset'")
    flagged_ds = work / "flagged" / "against-check"
    shutil.rmtree(work / "flagged", ignore_errors=True)
    flagged = with_smooth(new, flagged_ds)
    run(report + [flagged_ds, "--out", work / "flagged.html"])
    fpage = (work / "flagged.html").read_text()
    hq = read(flagged_ds, "hq")
    want_rows = hq[~hq["smooth"]]
    n_hq = len(hq)
    if f"{len(want_rows)} of {n_hq} hq rows have" not in fpage or len(want_rows) != flagged or not flagged:
        problems.append(f"fragile count: {flagged} flagged, the page does not say '{len(want_rows)} of {n_hq}'")
    frag = fpage[fpage.index("id='fragile'"):fpage.index("id='poles'")]
    missing = [k for k in want_rows["baseline_key"] if k not in frag]
    listed = len(re.findall(r"<tr><td", frag))
    if missing or listed != len(want_rows):
        problems.append(f"fragile table: {listed} rows listed, {len(want_rows)} flagged, {len(missing)} missing")
    print(f"check_report_against: fragility flags: {len(want_rows)} flagged hq rows listed")
    for pr in problems:
        print(f"check_report_against: FAIL: {pr}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
