#!/usr/bin/env bash
# CI step: the Python package `rotorsweep` (python/). Creates a fresh virtual
# environment, installs the test dependencies (python/requirements-test.txt),
# then `pip install ./python`, which builds the extension from this repository's
# sources with maturin as the PEP 517 backend (reusing the release build in
# CARGO_TARGET_DIR, default target/: only pyo3 and the binding are compiled,
# docs/python.md §6), and runs python/tests with pytest: the tables against the
# CLI's Parquet dataset, gradients against finite differences, OpenMDAO's
# check_partials, and the worked optimization of docs/python.md §4 (15 design
# variables, total and finite-difference gradients) whose optima a fresh
# `rotorsweep run` confirms. About 7 min on this project's loaded 2-core
# machine, most of it that optimization.
#
#   bash scripts/ci_python_package.sh
# Environment: ROTORSWEEP_BIN (the CLI the package is compared with; default:
# the release build), CARGO_TARGET_DIR (as cargo).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
if [ -z "${ROTORSWEEP_BIN:-}" ]; then
  (cd "$root" && cargo build --release --locked --quiet --bin rotorsweep)
  export ROTORSWEEP_BIN="$CARGO_TARGET_DIR/release/rotorsweep"
fi
python3 -m venv "$work/venv"
py="$work/venv/bin/python"
"$py" -m pip install --quiet --disable-pip-version-check -r "$root/python/requirements-test.txt"
start=$(date +%s)
"$py" -m pip install --quiet --disable-pip-version-check --no-cache-dir "$root/python"
echo "== pip install ./python: $(( $(date +%s) - start )) s"
# from another folder: the installed package, not the source tree, is imported
cd "$work"
"$py" -c 'import rotorsweep, time; t0 = time.perf_counter(); t = rotorsweep.analyze("bo105", 80.0); print(f"analyze(bo105, 80 kt, total): {time.perf_counter() - t0:.2f} s, tables {sorted(t)}")'
"$py" -m pytest -q -p no:cacheprovider "$root/python/tests"
echo "ci_python_package: ok"
