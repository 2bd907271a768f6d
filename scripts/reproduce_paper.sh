#!/usr/bin/env bash
# The paper's study end to end (issue 7): runs the shipped specs
# sweeps/paper-bo105.toml, sweeps/paper-uh60.toml and sweeps/step-study.toml
# into out/, draws the figures into docs/figures/ and writes
# docs/paper-reproduction.md. Python packages: scripts/requirements.txt in a
# virtual environment (ROTORSWEEP_VENV, default .venv, created if missing).
#
#   bash scripts/reproduce_paper.sh [--threads N]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --quiet --bin rotorsweep
bin="${CARGO_TARGET_DIR:-$root/target}/release/rotorsweep"
venv="${ROTORSWEEP_VENV:-$root/.venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r scripts/requirements.txt
py="$venv/bin/python"

out="$root/out"
for spec in paper-bo105 paper-uh60 step-study; do
  rm -rf "$out/$spec"
  "$bin" run "sweeps/$spec.toml" --out "$out" "$@"
done
"$bin" modes --config bo105 --rotor-speed 0.2:1.2:0.05 --format csv > "$out/fan-bo105.csv"
"$bin" modes --config uh60 --rotor-speed 0.2:1.2:0.05 --format csv > "$out/fan-uh60.csv"
rm -rf docs/figures
"$py" scripts/paper_figures.py "$out/paper-bo105" "$out/paper-uh60" "$out/step-study" \
  --fan "$out/fan-bo105.csv" --fan "$out/fan-uh60.csv" --out docs/figures
"$py" scripts/paper_report.py --bo105 "$out/paper-bo105" --uh60 "$out/paper-uh60" \
  --step "$out/step-study" --figures docs/figures --out docs/paper-reproduction.md
