#!/usr/bin/env python3
"""Tries many malformed inputs on the rotorsweep binary as a new user would —
configuration files, sweep specs and command-line flags — and checks that
each is refused the way the README promises: exit code 2, one line, naming
the file (with the key and its line) or the flag, no panic. Standard library
only.

    python scripts/malformed_inputs.py --binary target/release/rotorsweep

Prints every input that is not refused properly and a last line
`N inputs: N refused properly, N not`; exits 1 if any is not.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

SPEC_HEAD = 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = [0, 40]\n'


def config_variants(base: str) -> list[tuple[str, str]]:
    """(label, text) of broken configurations."""
    out = []

    def sub(label: str, pattern: str, repl: str, count: int = 1) -> None:
        text, n = re.subn(pattern, repl, base, count=count, flags=re.M)
        assert n, label
        out.append((label, text))

    numeric = ["blades", "radius_m", "omega_rad_s", "precone_deg", "shaft_tilt_deg",
               "reference_collective_deg", "offset", "elements", "aero_root_cutout", "tip_loss",
               "structural_damping_ratio", "mass_kg_m", "gj_nm2", "ei_flap_nm2", "ei_lag_nm2",
               "k_m2_m", "chord_m", "twist_deg", "mass_kg", "ixx_kgm2", "izz_kgm2", "area_m2"]
    for key in numeric:
        for value in ["-1", "0", "nan", "inf", "1e300", '"x"', "[]"]:
            # valid values: angles may be zero or negative, some quantities zero
            if key in ("precone_deg", "shaft_tilt_deg", "reference_collective_deg", "twist_deg") and value in ("0", "-1"):
                continue
            if key in ("offset", "structural_damping_ratio", "aero_root_cutout", "area_m2") and value == "0":
                continue
            sub(f"{key} = {value}", rf"^{key} = [^\n#]*", f"{key} = {value} ")
    sub("clockwise", r'^rotation = "counter_clockwise"', 'rotation = "clockwise"')
    sub("rotation typo", r'^rotation = "counter_clockwise"', 'rotation = "ccw"')
    sub("root type typo", r'^type = "hingeless"', 'type = "hingles"')
    sub("elements + boundaries", r"^elements = 10", "elements = 10\nelement_boundaries = [0.1, 0.5, 1.0]")
    sub("boundaries not from root", r"^elements = 10", "element_boundaries = [0.2, 0.5, 1.0]")
    sub("boundaries decreasing", r"^elements = 10", "element_boundaries = [0.1, 0.6, 0.5, 1.0]")
    sub("missing airfoil", r"^airfoil = .*", 'airfoil = "nowhere.c81"')
    sub("empty airfoil", r"^airfoil = .*", 'airfoil = ""')
    sub("no name", r'^name = .*\n', "")
    sub("empty name", r'^name = .*', 'name = ""')
    sub("unknown key", r"^precone_deg", "precone_dge")
    sub("unknown table", r"^\[fuselage\]", "[fuselag]")
    sub("missing table", r"^\[vertical_fin\]\n(?:[^\[].*\n)*", "")
    sub("no value", r"^radius_m = 4.91", "radius_m =")
    sub("no equals", r"^radius_m = 4.91", "radius_m 4.91")
    sub("open array", r"^hub_position_m = \[([^\]]*)\]", r"hub_position_m = [\1")
    sub("open string", r'^airfoil = "naca23012"', 'airfoil = "naca23012')
    sub("duplicate key", r"^radius_m = 4.91", "radius_m = 4.91\nradius_m = 4.91")
    sub("short hub position", r"^hub_position_m = \[[^\]]*\]", "hub_position_m = [0.0, 0.0]")
    sub("table length mismatch", r"^drag_m2 = \[([^\]]*)\]", r"drag_m2 = [\1, 1.0]")
    sub("design element 0", r"^\[fuselage\]", "[[design.station]]\nelements = [0]\n\n[fuselage]")
    sub("design element 99", r"^\[fuselage\]", "[[design.station]]\nelements = [99]\n\n[fuselage]")
    sub("feedback state typo", r"^\[fuselage\]", '[[feedback]]\nstate = "qq"\ncontrol = "theta1s"\ngain = 0.1\n\n[fuselage]')
    sub("stations out of order", r"^r = 1\.0", "r = 0.05")
    sub("one station", r"^\[\[blade\.station\]\]\n(?:[^\[].*\n)*", "")
    sub("cg beyond gyration", r"^cg_offset_m = .*", "cg_offset_m = 5.0")
    sub("lag damper on a rigid clamp", r"^offset = 0.1 ", "offset = 0.1\nlag_damper_nms_rad = 100.0 ")
    return out


def spec_variants() -> list[tuple[str, str]]:
    h = SPEC_HEAD
    return [
        ("spec no name", 'configurations = ["bo105"]\nspeeds_kt = [0]\n'),
        ("spec bad name", 'name = "../x"\nconfigurations = ["bo105"]\nspeeds_kt = [0]\n'),
        ("spec no configurations", 'name = "t"\nspeeds_kt = [0]\n'),
        ("spec empty configurations", 'name = "t"\nconfigurations = []\nspeeds_kt = [0]\n'),
        ("spec unknown configuration", 'name = "t"\nconfigurations = ["bo106"]\nspeeds_kt = [0]\n'),
        ("spec duplicate configuration", 'name = "t"\nconfigurations = ["bo105", "bo105"]\nspeeds_kt = [0]\n'),
        ("spec speed 300", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = [0, 300]\n'),
        ("spec speed -1", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = [-1]\n'),
        ("spec speed nan", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = [nan]\n'),
        ("spec speed string", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = ["fast"]\n'),
        ("spec speeds empty", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = []\n'),
        ("spec speed repeated", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt = [40, 40]\n'),
        ("spec gj 0", h + "[design]\ngj_scale = [0.0]\n"),
        ("spec gj 1e308", h + "[design]\ngj_scale = [1e308]\n"),
        ("spec gj 1e-9", h + "[design]\ngj_scale = [1e-9]\n"),
        ("spec ei_lag 1e6", h + "[design]\nei_lag_scale = [1e6]\n"),
        ("spec station 1e9", h + "[[design.station]]\nelements = [2]\ngj_scale = [1e9]\n"),
        ("spec station element 11", h + "[[design.station]]\nelements = [11]\n"),
        ("spec station no elements", h + "[[design.station]]\nelements = []\n"),
        ("spec station element twice", h + "[[design.station]]\nelements = [2, 2]\n"),
        ("spec modes 0", h + "[analysis]\nmodes = 0\n"),
        ("spec modes 40", h + "[analysis]\nmodes = 40\n"),
        ("spec modes -1", h + "[analysis]\nmodes = -1\n"),
        ("spec harmonics 5", h + "[analysis]\nharmonics = 5\n"),
        ("spec harmonics 12", h + "[analysis]\nharmonics = 12\n"),
        ("spec harmonics 0", h + "[analysis]\nharmonics = 0\n"),
        ("spec azimuths 0", h + "[analysis]\nazimuths = 0\n"),
        ("spec azimuths 100000", h + "[analysis]\nazimuths = 100000\n"),
        ("spec through typo", h + '[analysis]\nthrough = "pole"\n'),
        ("spec unknown analysis key", h + "[analysis]\nmode = 4\n"),
        ("spec method typo", h + '[sensitivities]\nmethods = ["fd_retrm"]\n'),
        ("spec parameter typo", h + '[sensitivities]\nparameters = ["gj"]\n'),
        ("spec fd step 0", h + '[sensitivities]\nmethods = ["fd_retrim"]\nfd_steps = [0.0]\n'),
        ("spec fd step 2", h + '[sensitivities]\nmethods = ["fd_retrim"]\nfd_steps = [2.0]\n'),
        ("spec elements 11", h + "[sensitivities]\nelements = [11]\n"),
        ("spec fd elements 11", h + "[sensitivities]\nfd_elements = [11]\n"),
        ("spec extrapolation 0", h + "[sensitivities]\nextrapolation_steps = [0.0]\n"),
        ("spec extrapolation 1.5", h + "[sensitivities]\nextrapolation_steps = [1.5]\n"),
        ("spec mte typo", h + '[hq]\nmte = "target_aquisition"\n'),
        ("spec axis typo", h + '[hq]\naxes = ["yaw"]\n'),
        ("spec omega_min 0", h + "[hq]\nomega_min_rad_s = 0.0\n"),
        ("spec omega_min 500", h + "[hq]\nomega_min_rad_s = 500.0\n"),
        ("spec open array", 'name = "t"\nconfigurations = ["bo105"\nspeeds_kt = [0]\n'),
        ("spec open array before table", h + "[design]\ngj_scale = [1.0, 2.0\n[analysis]\nmodes = 4\n"),
        ("spec no value", 'name = "t"\nconfigurations = ["bo105"]\nspeeds_kt =\n'),
        ("spec unknown table", h + "[desing]\ngj_scale = [1.0]\n"),
        ("spec duplicate key", h + "speeds_kt = [0]\n"),
    ]


def cli_variants() -> list[tuple[str, list[str]]]:
    t = ["trim", "--config", "bo105", "--speed-kt"]
    m = ["modes", "--config", "bo105"]
    lin = ["linearize", "--config", "bo105", "--out", "x.parquet", "--speed-kt"]
    return [
        ("trim speed -5", t + ["-5"]),
        ("trim speed 300", t + ["300"]),
        ("trim speed range to 400", t + ["0:400:100"]),
        ("trim speed text", t + ["fast"]),
        ("trim speed empty", t + [""]),
        ("trim speed bad range", t + ["80:0:10"]),
        ("trim azimuths 0", t + ["0", "--azimuths", "0"]),
        ("trim azimuths -3", t + ["0", "--azimuths", "-3"]),
        ("trim azimuths 1e9", t + ["0", "--azimuths", "1000000000"]),
        ("trim harmonics 0", t + ["0", "--harmonics", "0"]),
        ("trim harmonics 5", t + ["0", "--harmonics", "5"]),
        ("trim harmonics 12", t + ["0", "--harmonics", "12"]),
        ("trim harmonics 8 azimuths 30", t + ["0", "--harmonics", "8", "--azimuths", "30"]),
        ("trim modes 0", t + ["0", "--modes", "0"]),
        ("trim modes 99", t + ["0", "--modes", "99"]),
        ("trim no speed", ["trim", "--config", "bo105"]),
        ("trim unknown config", ["trim", "--config", "bo106", "--speed-kt", "0"]),
        ("modes modes 0", m + ["--modes", "0"]),
        ("modes modes -1", m + ["--modes", "-1"]),
        ("modes modes beyond DOFs", m + ["--set", "blade.elements=1", "--modes", "12"]),
        ("modes rotor speed -1", m + ["--rotor-speed", "-1"]),
        ("modes rotor speed 0", m + ["--rotor-speed", "0"]),
        ("modes rotor speed 50", m + ["--rotor-speed", "50"]),
        ("modes format typo", m + ["--format", "xml"]),
        ("set empty part", m + ["--set", "rotor..blades=3"]),
        ("set leading dot", m + ["--set", ".rotor.blades=3"]),
        ("set trailing dot", m + ["--set", "rotor.blades.=3"]),
        ("set bad index", m + ["--set", "blade.station[x].gj_nm2=1"]),
        ("set open index", m + ["--set", "blade.station[0.gj_nm2=1"]),
        ("set index out of range", m + ["--set", "blade.station[5].gj_nm2=1"]),
        ("set unknown key", m + ["--set", "rotor.blade=3"]),
        ("set unknown table", m + ["--set", "rotr.blades=3"]),
        ("set no equals", m + ["--set", "rotor.blades"]),
        ("set empty key", m + ["--set", "=3"]),
        ("set wrong type", m + ["--set", "rotor.blades=many"]),
        ("set negative scale", m + ["--set", "design.gj_scale=-1"]),
        ("set 2 blades", m + ["--set", "rotor.blades=2"]),
        ("set clockwise", m + ["--set", 'rotor.rotation="clockwise"']),
        ("set absurd omega", m + ["--set", "rotor.omega_rad_s=1e6"]),
        ("set table to number", m + ["--set", "rotor=3"]),
        ("linearize speed -5", lin + ["-5"]),
        ("linearize speed 999", lin + ["999"]),
        ("linearize azimuths 0", lin + ["0", "--azimuths", "0"]),
        ("linearize modes 0", lin + ["0", "--modes", "0"]),
        ("hq omega-min 0", ["hq", "--state-space", "model.json", "--omega-min", "0"]),
        ("hq omega-min -1", ["hq", "--state-space", "model.json", "--omega-min", "-1"]),
        ("hq omega-min 1000", ["hq", "--state-space", "model.json", "--omega-min", "1000"]),
        ("hq missing file", ["hq", "--state-space", "nowhere.json"]),
        ("run threads 5000", ["run", "spec.toml", "--threads", "5000"]),
        ("run threads -1", ["run", "spec.toml", "--threads", "-1"]),
        ("run chunk 0", ["run", "spec.toml", "--chunk-baselines", "0"]),
        ("run flush -1", ["run", "spec.toml", "--flush-seconds", "-1"]),
        ("run flush nan", ["run", "spec.toml", "--flush-seconds", "nan"]),
        ("run shard -1/3", ["run", "spec.toml", "--shard", "-1/3"]),
        ("run shard 3/3", ["run", "spec.toml", "--shard", "3/3"]),
        ("run shard 0/0", ["run", "spec.toml", "--shard", "0/0"]),
        ("run shard text", ["run", "spec.toml", "--shard", "a/b"]),
        ("run overwrite with shard", ["run", "spec.toml", "--overwrite", "--shard", "0/2"]),
        ("run resume and overwrite", ["run", "spec.toml", "--overwrite", "--resume"]),
        ("run missing spec", ["run", "nowhere.toml"]),
        ("plan shard 5/2", ["plan", "spec.toml", "--shard", "5/2"]),
        ("unknown command", ["frobnicate"]),
        ("unknown flag", ["modes", "--config", "bo105", "--mdoes", "4"]),
    ]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", default="rotorsweep")
    args = ap.parse_args()
    binary = str(Path(args.binary).resolve()) if Path(args.binary).exists() else args.binary
    base = subprocess.run([binary, "configs", "show", "bo105"], capture_output=True, text=True, check=True).stdout
    good, bad = 0, []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "spec.toml").write_text(SPEC_HEAD + '[analysis]\nthrough = "modes"\n')
        (d / "model.json").write_text("{}")

        def judge(label: str, argv: list[str], names: list[str], located: bool) -> None:
            nonlocal good
            p = subprocess.run([binary, *argv], cwd=d, capture_output=True, text=True, timeout=120)
            err = p.stderr.strip()
            lines = err.splitlines()
            problems = []
            if p.returncode != 2:
                problems.append(f"exit {p.returncode}")
            if len(lines) != 1:
                problems.append(f"{len(lines)} lines")
            if "panicked" in err:
                problems.append("panic")
            if not any(n in err for n in names):
                problems.append(f"names none of {names}")
            if located and not re.search(r":\d+:\d+: key `", err):
                problems.append("no line:column and key")
            if problems:
                bad.append(f"{label}: {', '.join(problems)}: {err[:300]!r}")
            else:
                good += 1

        for label, text in config_variants(base):
            (d / "heli.toml").write_text(text)
            judge(label, ["modes", "--config", "heli.toml"], ["heli.toml"], located=True)
        for label, text in spec_variants():
            (d / "bad.toml").write_text(text)
            judge(label, ["plan", "bad.toml"], ["bad.toml"], located=True)
        for label, argv in cli_variants():
            flags = [a for a in argv if a.startswith("--")] + [a for a in argv if a.endswith(".toml") or a.endswith(".json")]
            names = flags + [argv[0], "--"] if flags else [argv[0], "subcommand"]
            judge(label, argv, names, located=False)
    for b in bad:
        print("NOT REFUSED PROPERLY:", b)
    total = good + len(bad)
    print(f"{total} inputs: {good} refused properly, {len(bad)} not")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
