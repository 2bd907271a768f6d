#!/usr/bin/env bash
# CI step: the README's set-up and tour, exactly as written, on a fresh clone.
# Clones this repository's committed HEAD into a temporary folder, takes every
# ```sh block of the README's "Set-up" and "A tour of the commands" sections in
# order, each up to its first ### subsection (so the check follows the README:
# edit the README, the check changes with it), runs them line by line in one
# shell from the clone's root, each of which must exit 0, and then requires
# `git status --porcelain` to be empty.
# The clone's `target/` is a link to this checkout's target directory, so the
# dependencies are not rebuilt (rotorsweep itself is, for the clone's path).
#
#   bash scripts/ci_readme_check.sh
# Environment: CARGO_TARGET_DIR (the build to reuse, default target/).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
target="${CARGO_TARGET_DIR:-$root/target}"
mkdir -p "$target"
target="$(cd "$target" && pwd)"

git clone --quiet "$root" "$work/clone"
clone="$work/clone"
ln -s "$target" "$clone/target"
# (a link is not the directory `target/` of .gitignore: the clone's own exclude file)
echo "/target" >> "$clone/.git/info/exclude"
# the README may be run with CARGO_TARGET_DIR unset: the link is the target
unset CARGO_TARGET_DIR

# the commands: one per line (a trailing backslash continues a line), in README order
(cd "$clone" && python3 - README.md) > "$work/steps.txt" <<'PY'
import re, sys
text = open(sys.argv[1], encoding="utf-8").read()
wanted = ("Set-up", "A tour of the commands")
sections = re.split(r"^## ", text, flags=re.M)
steps = []
for sec in sections:
    title = sec.split("\n", 1)[0].strip()
    if title not in wanted:
        continue
    # the section's own text, up to its first subsection (the tour is followed by
    # reference subsections whose commands need other data, e.g. a night's datasets)
    sec = re.split(r"^### ", sec, flags=re.M)[0]
    for block in re.findall(r"^```sh\n(.*?)^```", sec, flags=re.M | re.S):
        line = ""
        for raw in block.splitlines():
            line += raw
            if line.endswith("\\"):
                line = line[:-1] + " "
                continue
            if line.strip():
                steps.append(line.strip())
            line = ""
if not steps:
    sys.exit("no ```sh commands found in the README's Set-up and tour sections")
print("\n".join(steps))
PY
n=$(wc -l < "$work/steps.txt")
echo "== README: $n commands of the set-up and the tour, on a fresh clone"

# one shell for all (the tour's `export PATH=...` must hold for the commands after it)
{
  echo 'set -o pipefail'
  echo 'cd "$1"'
  k=0
  while IFS= read -r cmd; do
    k=$((k + 1))
    q=$(printf '%q' "$cmd")
    echo "t0=\$SECONDS"
    echo "printf '[%d/%d] %s\n' $k $n $q"
    # the command on a line of its own (a trailing comment ends with the line)
    echo "{"
    echo "$cmd"
    echo "} > \"\$2/step$k.log\" 2>&1 || { rc=\$?; echo \"README command failed (exit \$rc): \"$q; tail -n 20 \"\$2/step$k.log\"; exit 1; }"
    echo "echo \"      ok, \$((SECONDS - t0)) s\""
  done < "$work/steps.txt"
} > "$work/run.sh"
bash "$work/run.sh" "$clone" "$work"

dirty=$(git -C "$clone" status --porcelain)
if [ -n "$dirty" ]; then
  echo "README commands left the tree dirty (git status --porcelain):"
  echo "$dirty"
  exit 1
fi
echo "ci_readme_check: $n passed, 0 failed; git status clean"
