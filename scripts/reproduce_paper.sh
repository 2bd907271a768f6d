#!/usr/bin/env bash
# The paper's study end to end (issue 7): runs the shipped specs
# sweeps/paper-bo105.toml, sweeps/paper-uh60.toml and sweeps/step-study.toml
# into out/, draws the figures and writes the report, all under
# out/paper-reproduction/ (untracked). With --docs it refreshes the committed
# copies instead, docs/figures/ and docs/paper-reproduction.md: the report
# quotes no timing (per-baseline timings are the t_*_s columns of each
# dataset's `baselines` table), so an unchanged model rewrites them byte for
# byte (PNGs: with the same matplotlib version). Python packages:
# scripts/requirements.txt in a virtual environment (ROTORSWEEP_VENV, default
# .venv, ignored by git; created if missing).
#
#   bash scripts/reproduce_paper.sh [--docs] [--threads N]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
docs=0
run_args=()
for a in "$@"; do
  if [ "$a" = "--docs" ]; then docs=1; else run_args+=("$a"); fi
done
cargo build --release --quiet --bin rotorsweep
bin="${CARGO_TARGET_DIR:-$root/target}/release/rotorsweep"
venv="${ROTORSWEEP_VENV:-$root/.venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r scripts/requirements.txt
py="$venv/bin/python"

out="$root/out"
if [ "$docs" = 1 ]; then
  dest="$root/docs"
else
  dest="$out/paper-reproduction"
fi
figures="$dest/figures"
report="$dest"/"paper-reproduction.md"
for spec in paper-bo105 paper-uh60 step-study; do
  rm -rf "$out/$spec"
  "$bin" run "sweeps/$spec.toml" --out "$out" ${run_args[@]+"${run_args[@]}"}
done
"$bin" modes --config bo105 --rotor-speed 0.2:1.2:0.05 --format csv > "$out/fan-bo105.csv"
"$bin" modes --config uh60 --rotor-speed 0.2:1.2:0.05 --format csv > "$out/fan-uh60.csv"
# only the figures this script draws: docs/figures also holds others'
# (python_*.png, scripts/optimize_rotor.py)
mkdir -p "$figures"
find "$figures" -maxdepth 1 -name '*.png' ! -name 'python_*' -delete
"$py" scripts/paper_figures.py "$out/paper-bo105" "$out/paper-uh60" "$out/step-study" \
  --fan "$out/fan-bo105.csv" --fan "$out/fan-uh60.csv" --out "$figures"
"$py" scripts/paper_report.py --bo105 "$out/paper-bo105" --uh60 "$out/paper-uh60" \
  --step "$out/step-study" --figures "$figures" --out "$report"
echo "report: $report"
