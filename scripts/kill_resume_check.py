#!/usr/bin/env python3
"""kill -9 at random moments of `rotorsweep run`, `run --overwrite` and
`run --resume`, each followed by `run --resume`: every final dataset must
equal a clean run of the same spec (scripts/compare_datasets.py, bit for bit,
timings aside) and pass `rotorsweep verify`.

    python scripts/kill_resume_check.py --binary target/release/rotorsweep [--kills 20] [--seed 1]

The spec is the engine's: 1600 baselines through the blade modes, committed
in chunks of 7 with no flush delay, so that kills land in every phase of a
commit (parts written, record renamed, parts renamed). Half the kill moments
are uniform over the measured duration of the command killed, the other half
uniform over its first EARLY_S seconds, where the folder is surveyed (every
recorded part checksummed), an overwrite removes the old results and the
first chunks are committed: a uniform draw over the whole run lands there
once in dozens of kills. `run --overwrite`
overwrites a complete dataset; `run --resume` resumes one a kill left
half-done. Prints one line per command with the counts (killed while
running, finished before the kill, final datasets equal, verified) and exits
1 if any final dataset differs or fails to verify. Needs polars (the
comparison is compare_datasets.py's, imported).
"""
from __future__ import annotations

import argparse
import contextlib
import io
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import compare_datasets  # noqa: E402

SPEC = """name = "t"
configurations = ["bo105", "uh60"]
speeds_kt = [0, 10, 20, 30, 40, 50, 60, 70, 80, 90]
[design]
gj_scale = [0.5, 0.625, 0.75, 0.875, 1.0, 1.125, 1.25, 1.375, 1.5, 1.625]
ei_flap_scale = [0.5, 0.75, 1.0, 1.25]
[[design.station]]
elements = [2, 3]
gj_scale = [0.9, 1.1]
[analysis]
modes = 4
through = "modes"
"""

RUN = ["run", "s.toml", "--quiet", "--chunk-baselines", "7", "--flush-seconds", "0"]

# the start of a command (see the docstring)
EARLY_S = 0.1


def agree(a: Path, b: Path) -> bool:
    """compare_datasets.py's comparison of two datasets, bit for bit."""
    args = argparse.Namespace(rtol=0.0, atol=0.0, show=0)
    ta, tb = compare_datasets.tables_of(a), compare_datasets.tables_of(b)
    if set(ta) != set(tb):
        return False
    problems = 0
    with contextlib.redirect_stdout(io.StringIO()):
        for name in ta:
            problems += compare_datasets.compare_table(
                name, compare_datasets.read_table(ta[name]), compare_datasets.read_table(tb[name]), args)
    return problems == 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--binary", default="target/release/rotorsweep")
    ap.add_argument("--kills", type=int, default=20, help="kills per command (default 20)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--keep", type=Path, help="keep the folders here (default: a temporary folder, removed)")
    a = ap.parse_args()
    binary = str(Path(a.binary).resolve())
    rng = random.Random(a.seed)
    work = a.keep or Path(tempfile.mkdtemp(prefix="rotorsweep-kill-"))
    work.mkdir(parents=True, exist_ok=True)
    (work / "s.toml").write_text(SPEC)

    def rotorsweep(args: list[str], check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run([binary, *args], cwd=work, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise SystemExit(f"rotorsweep {' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
        return p

    def killed_at(args: list[str], delay: float) -> bool:
        """Starts `rotorsweep args`, kill -9 after `delay` s; True if it was still running."""
        child = subprocess.Popen([binary, *args], cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay)
        running = child.poll() is None
        if running:
            child.kill()  # SIGKILL
        child.wait()
        return running

    t0 = time.monotonic()
    rotorsweep(RUN + ["--out", "clean"])
    duration = time.monotonic() - t0
    clean = work / "clean" / "t"
    print(f"clean run: {duration:.2f} s; kill moments uniform in [0, duration of the command] "
          f"and (every other one) in [0, {EARLY_S} s]; seed {a.seed}")
    # a half-done dataset to resume, left by a kill half-way
    killed_at(RUN + ["--out", "half"], 0.5 * duration)
    half = work / "half" / "t"

    failures = 0
    for label, extra, start, length in [
        ("run", [], None, duration),
        ("run --overwrite", ["--overwrite"], clean, duration),
        ("run --resume", ["--resume"], half, 0.5 * duration),
    ]:
        killed = finished = equal = verified = 0
        for i in range(a.kills):
            out = work / f"k-{label.replace(' ', '').replace('-', '')}-{i}"
            shutil.rmtree(out, ignore_errors=True)
            if start is not None:
                shutil.copytree(start, out / "t")
            moment = rng.uniform(0.0, length if i % 2 == 0 else min(length, EARLY_S))
            if killed_at(RUN + ["--out", str(out)] + extra, moment):
                killed += 1
            else:
                finished += 1
            p = rotorsweep(RUN + ["--out", str(out), "--resume"], check=False)
            if p.returncode != 0:
                print(f"  {label} #{i}: the resume exited {p.returncode}: {p.stderr.strip()[:300]}")
            same = p.returncode == 0 and agree(clean, out / "t")
            ok = rotorsweep(["verify", str(out / "t")], check=False).returncode == 0
            equal += same
            verified += ok
            if not (same and ok):
                failures += 1
                print(f"  {label} #{i}: {'equal' if same else 'DIFFERS'}, {'verified' if ok else 'VERIFY FAILED'} ({out})")
            elif a.keep is None:
                shutil.rmtree(out, ignore_errors=True)
        print(f"{label}: {a.kills} kills ({killed} while running, {finished} after it had finished), "
              f"then --resume: {equal} equal to the clean run, {verified} verified")
    if a.keep is None and failures == 0:
        shutil.rmtree(work, ignore_errors=True)
    print("kill_resume_check: " + ("ok" if failures == 0 else f"{failures} FAILED (folders kept in {work})"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
