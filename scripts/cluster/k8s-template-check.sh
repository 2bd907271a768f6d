#!/usr/bin/env bash
# Checks scripts/cluster/k8s-indexed-job.yaml without a Kubernetes cluster:
#  1. its structure (PyYAML): one batch/v1 Job, completionMode Indexed,
#     completions = parallelism = the container's SHARDS, a per-index retry
#     limit with restartPolicy Never, a `/bin/sh -c` command whose script runs
#     `rotorsweep run` with `--shard "$JOB_COMPLETION_INDEX/$SHARDS" --resume`,
#     its --out folder on a mounted volume backed by a claim, the spec one of
#     sweeps/ (the image copies sweeps/ to /sweeps), resources with a memory
#     limit;
#  2. the container's command itself, run once per index k = 0…SHARDS−1, all
#     at once as the pods would, each with only the pod's environment (the
#     template's env plus JOB_COMPLETION_INDEX=k), the volume's mount path
#     mapped to a local folder and the spec path to a small spec (through the
#     sensitivities, semi-analytical only: the nightly spec would take minutes):
#     the dataset must equal an unsharded `rotorsweep run` of that spec, bit for
#     bit (scripts/compare_datasets.py), and pass scripts/check_dataset.py.
#
#   bash scripts/cluster/k8s-template-check.sh [TEMPLATE]   # prints `N passed, M failed`
#
# Environment: ROTORSWEEP_BIN (default target/release/rotorsweep),
# ROTORSWEEP_VENV (default .venv, created with scripts/requirements.txt).
# Needs no root. Exit status 0 when every check passed, 1 otherwise.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
template="${1:-$root/scripts/cluster/k8s-indexed-job.yaml}"
bin="${ROTORSWEEP_BIN:-$root/target/release/rotorsweep}"
[ -x "$bin" ] || { echo "k8s-template-check: error: ROTORSWEEP_BIN: $bin is not an executable" >&2; exit 2; }
bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")"
venv="${ROTORSWEEP_VENV:-$root/.venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$root/scripts/requirements.txt"
py="$venv/bin/python"
w="$(mktemp -d "${TMPDIR:-/tmp}/rotorsweep-k8s.XXXXXX")"
trap 'rm -rf "$w"' EXIT
mkdir -p "$w/bin"
ln -s "$bin" "$w/bin/rotorsweep"

# 1. structure; writes the container's command, script, env and mounts as JSON
"$py" - "$template" "$root" "$w/pod.json" << 'EOF'
import json, shlex, sys
from pathlib import Path
import yaml

template, root, out = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
passed = failed = 0
def check(ok, what):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print(f"FAIL: {template.name}: {what}")
    return ok

docs = [d for d in yaml.safe_load_all(template.read_text()) if d is not None]
check(len(docs) == 1, f"one document, not {len(docs)}")
job = docs[0]
check(job.get("apiVersion") == "batch/v1", "apiVersion batch/v1")
check(job.get("kind") == "Job", "kind Job")
check(bool(job.get("metadata", {}).get("name")), "metadata.name")
spec = job.get("spec", {})
check(spec.get("completionMode") == "Indexed", "spec.completionMode Indexed")
completions, parallelism = spec.get("completions"), spec.get("parallelism")
check(isinstance(completions, int) and completions >= 1, "spec.completions a positive integer")
check(isinstance(parallelism, int) and 1 <= parallelism <= (completions or 0), "1 <= spec.parallelism <= completions")
limit = spec.get("backoffLimitPerIndex")
check(isinstance(limit, int) and limit >= 0, "spec.backoffLimitPerIndex a non-negative integer (a failed index is retried and resumes)")
pod = spec.get("template", {}).get("spec", {})
# Kubernetes requires restartPolicy Never with backoffLimitPerIndex
check(pod.get("restartPolicy") == "Never", "template.spec.restartPolicy Never (required by backoffLimitPerIndex)")
containers = pod.get("containers", [])
check(len(containers) == 1, "one container")
c = containers[0] if containers else {}
check(bool(c.get("name")) and bool(c.get("image")), "container name and image")
env = {e["name"]: str(e["value"]) for e in c.get("env", []) if "value" in e}
check(env.get("SHARDS") == str(completions), f"container env SHARDS ({env.get('SHARDS')}) = completions ({completions})")
check(c.get("command") == ["/bin/sh", "-c"], "command [/bin/sh, -c]")
args = c.get("args", [])
check(isinstance(args, list) and len(args) == 1 and isinstance(args[0], str), "args: one shell script")
script = args[0] if args else ""
words = shlex.split(script)
check(words[:3] == ["exec", "rotorsweep", "run"], "the script execs `rotorsweep run`")
def flag(name):
    return words[words.index(name) + 1] if name in words[:-1] else None
check(flag("--shard") == "$JOB_COMPLETION_INDEX/$SHARDS", "--shard \"$JOB_COMPLETION_INDEX/$SHARDS\"")
check("--resume" in words, "--resume (a retried pod resumes)")
check(flag("--threads") is not None, "--threads given")
spec_path = words[3] if len(words) > 3 else ""
check(spec_path.startswith("/sweeps/") and (root / "sweeps" / spec_path[len("/sweeps/"):]).is_file(),
      f"the spec {spec_path} is one of sweeps/ (copied to /sweeps in the image)")
out_dir = flag("--out") or ""
volumes = {v["name"]: v for v in pod.get("volumes", [])}
mounts = c.get("volumeMounts", [])
mount = next((m for m in mounts if out_dir == m["mountPath"] or out_dir.startswith(m["mountPath"].rstrip("/") + "/")), None)
check(mount is not None, f"--out {out_dir} on a mounted volume")
if mount:
    v = volumes.get(mount["name"], {})
    check(bool(v.get("persistentVolumeClaim", {}).get("claimName")), f"volume {mount['name']} backed by a claim (ReadWriteMany)")
res = c.get("resources", {})
check(bool(res.get("requests", {}).get("cpu")) and bool(res.get("limits", {}).get("memory")), "cpu request and memory limit")
json.dump({"command": c.get("command"), "script": script, "env": env, "spec": spec_path,
           "mounts": [m["mountPath"] for m in mounts], "completions": completions,
           "passed": passed, "failed": failed}, out.open("w"))
EOF
read -r passed failed < <("$py" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["passed"], d["failed"])' "$w/pod.json")
check() { # check WHAT COMMAND...
  local what="$1"
  shift
  if "$@"; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: $what"; fi
}

# 2. the container's command, one process per index, all at once
cat > "$w/k8s-check.toml" << 'EOF'
name = "k8s-check"
configurations = ["bo105", "uh60"]
speeds_kt = [0, 80]
[design]
gj_scale = [0.8, 1.0, 1.25, 1.5]
ei_flap_scale = [0.9, 1.1]
[sensitivities]
methods = ["semi_analytical"]
EOF
jq_() { "$py" -c 'import json,sys; d=json.load(open(sys.argv[1])); v=d[sys.argv[2]]; print(*v, sep="\n") if isinstance(v, list) else print(v)' "$w/pod.json" "$1"; }
script="$(jq_ script)"
shards="$(jq_ completions)"
spec_path="$(jq_ spec)"
script="${script//"$spec_path"/"$w/k8s-check.toml"}"
n=0
while read -r m; do
  n=$((n + 1))
  mkdir -p "$w/volume$n"
  script="${script//"$m"/"$w/volume$n"}"
done < <(jq_ mounts)
mapfile -t envs < <("$py" -c 'import json,sys; [print(f"{k}={v}") for k, v in json.load(open(sys.argv[1]))["env"].items()]' "$w/pod.json")
mapfile -t command < <(jq_ command)
echo "k8s-template-check: $shards pods of: ${command[*]} '$script'"
pids=()
for k in $(seq 0 $((shards - 1))); do
  env -i PATH="$w/bin:/usr/bin:/bin" HOME="$w" "${envs[@]}" JOB_COMPLETION_INDEX="$k" \
    "${command[@]}" "$script" > "$w/pod-$k.log" 2>&1 &
  pids+=("$!")
done
bad=0
for k in "${!pids[@]}"; do
  rc=0
  wait "${pids[$k]}" || rc=$?
  [ "$rc" = 0 ] || { bad=$((bad + 1)); echo "  pod $k: exit $rc: $(tail -1 "$w/pod-$k.log")"; }
done
check "all $shards pod commands exit 0" test "$bad" = 0
out_local="$(ls -d "$w"/volume*/*/k8s-check 2> /dev/null | head -1)"
check "the dataset is on the mapped volume" test -d "$out_local"
parts_per_index() {
  local k
  for k in $(seq 0 $((shards - 1))); do
    compgen -G "$out_local/baselines/part-s${k}of${shards}-r001-*.parquet" > /dev/null \
      || { echo "  no part of index $k: $(ls "$out_local/baselines" | tr '\n' ' ')"; return 1; }
  done
}
check "every index wrote its parts" parts_per_index
"$bin" run "$w/k8s-check.toml" --out "$w/ref" --quiet
quiet() { "$@" > "$w/out.txt" 2>&1 || { tail -5 "$w/out.txt"; return 1; }; }
check "the pods' dataset = the unsharded dataset, bit for bit" \
  quiet "$py" "$root/scripts/compare_datasets.py" "$out_local" "$w/ref/k8s-check"
check "check_dataset.py on the pods' dataset" \
  quiet "$py" "$root/scripts/check_dataset.py" "$out_local" --binary "$bin"
# a retried pod (same index again) resumes: nothing to do, nothing changed
before="$(cd "$out_local" && find . -name '*.parquet' | sort | xargs sha256sum)"
rc=0
env -i PATH="$w/bin:/usr/bin:/bin" HOME="$w" "${envs[@]}" JOB_COMPLETION_INDEX=3 "${command[@]}" "$script" > "$w/retry.log" 2>&1 || rc=$?
check "a retried pod (index 3) exits 0" test "$rc" = 0
check "a retried pod changes no part" test "$before" = "$(cd "$out_local" && find . -name '*.parquet' | sort | xargs sha256sum)"
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
