#!/usr/bin/env bash
# The cluster path on a real Slurm: starts a private single-node Slurm cluster
# on localhost (munged, slurmctld, slurmd from Debian's `munge` and
# `slurm-wlm`, installed with apt-get if missing), submits the shipped
# scripts/cluster/slurm-array.sbatch unchanged, and checks the dataset:
#
#  1. an array with a throttle (--array=0-7%2) over sweeps/slurm-check.toml
#     gives the same dataset as an unsharded `rotorsweep run` of the spec
#     (every table, row and value bit for bit, timing columns aside:
#     scripts/compare_datasets.py) and passes scripts/check_dataset.py;
#  2. a second array (--array=0-1) loses one task to `scancel` and the other
#     to `kill -9` of its rotorsweep process, each after its first committed
#     part; then, as docs/cluster.md says, the cancelled task is requeued
#     (`scontrol requeue`), the killed one resubmitted alone
#     (`SHARDS=2 sbatch --array=0`) and the whole array submitted again:
#     the parts committed before the kills are untouched, no baseline is
#     duplicated or missing, and the dataset equals the unsharded one;
#  3. the daemons are stopped by their pids and the cluster's folder removed.
#
#   sudo bash scripts/cluster/local-slurm-check.sh     # prints `N passed, M failed`
#
# Everything the cluster needs (slurm.conf, munge key and socket, state,
# spool, logs, the datasets) lives in one fresh folder under $TMPDIR, on
# ports chosen free, so nothing under /etc is written and a Slurm or munge
# already on the machine is left alone; installing the packages is the only
# lasting change. Needs root (slurmd runs jobs as their user). Environment:
#   ROTORSWEEP_BIN     the binary (default target/release/rotorsweep)
#   ROTORSWEEP_VENV    Python virtual environment (default .venv; created
#                      with scripts/requirements.txt if missing)
#   ROTORSWEEP_SLURM_CHECK_SKIP_UNLESS_ROOT=1   not root: print why and exit 0
#   ROTORSWEEP_SLURM_CHECK_LOGS=DIR   keep slurm.conf, the daemons' logs, the
#                      completion log and the tasks' logs in DIR
# Exit status: 0 when every check passed, 1 when one failed, 2 when the check
# could not run (not root, no packages, the cluster did not start).
set -euo pipefail
{ # read whole before it runs: editing the file meanwhile cannot change a running check
root="$(cd "$(dirname "$0")/../.." && pwd)"
say() { echo "local-slurm-check: $*"; }
die() { echo "local-slurm-check: error: $*" >&2; exit 2; }

if [ "$(id -u)" != 0 ]; then
  if [ -n "${ROTORSWEEP_SLURM_CHECK_SKIP_UNLESS_ROOT:-}" ]; then
    say "skipped: not root (uid $(id -u)); slurmd and the package install need root"
    exit 0
  fi
  die "must run as root (it installs slurm-wlm and munge if missing and starts munged, slurmctld and slurmd); set ROTORSWEEP_SLURM_CHECK_SKIP_UNLESS_ROOT=1 to skip instead"
fi

bin="${ROTORSWEEP_BIN:-$root/target/release/rotorsweep}"
[ -x "$bin" ] || die "ROTORSWEEP_BIN: $bin is not an executable (build it: cargo build --release)"
bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")"
spec="$root/sweeps/slurm-check.toml"
sbatch_script="$root/scripts/cluster/slurm-array.sbatch"

# --- packages ---------------------------------------------------------------
need=(munged mungekey slurmctld slurmd sbatch squeue scancel scontrol sinfo)
missing() { for c in "${need[@]}"; do command -v "$c" > /dev/null || { echo "$c"; return; }; done; }
if [ -n "$(missing)" ]; then
  say "installing slurm-wlm and munge (apt-get; $(missing) is missing)"
  command -v apt-get > /dev/null || die "$(missing) is missing and there is no apt-get to install slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  # the packages' init scripts would start a system munged and Slurm daemons:
  # Debian's policy-rc.d mechanism (exit 101) stops that, for the install only
  policy=""
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    policy=/usr/sbin/policy-rc.d
    printf '#!/bin/sh\nexit 101\n' > "$policy" && chmod 755 "$policy"
  fi
  rc=0
  { apt-get update -qq > /dev/null && apt-get install -y -qq slurm-wlm munge > /dev/null; } || rc=$?
  [ -z "$policy" ] || rm -f "$policy"
  [ "$rc" = 0 ] || die "apt-get update && apt-get install -y slurm-wlm munge failed (exit $rc)"
  [ -z "$(missing)" ] || die "$(missing) still missing after installing slurm-wlm and munge"
fi

venv="${ROTORSWEEP_VENV:-$root/.venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$root/scripts/requirements.txt"
py="$venv/bin/python"

# --- the private cluster ----------------------------------------------------
w="$(mktemp -d "${TMPDIR:-/tmp}/rotorsweep-slurm.XXXXXX")"
chmod 755 "$w"                       # munged wants its socket's folders searchable by all
mkdir -p "$w/etc" "$w/munge" "$w/run" "$w/state" "$w/spool" "$w/log" "$w/bin" "$w/submit"
chmod 700 "$w/munge"
export SLURM_CONF="$w/etc/slurm.conf"
ln -s "$bin" "$w/bin/rotorsweep"     # sbatch exports this shell's PATH to the tasks
export PATH="$w/bin:$PATH"
unset SHARDS

stop_pidfile() { # stops the daemon of a pid file by its pid; waits up to 20 s
  local f="$1" pid
  [ -s "$f" ] || return 0
  pid="$(cat "$f")"
  kill -0 "$pid" 2> /dev/null || return 0
  kill "$pid" 2> /dev/null || true
  for _ in $(seq 100); do kill -0 "$pid" 2> /dev/null || return 0; sleep 0.2; done
  kill -9 "$pid" 2> /dev/null || true
}
cleaned=""
cleanup() {
  [ -z "$cleaned" ] || return 0
  cleaned=1
  if [ -n "${ROTORSWEEP_SLURM_CHECK_LOGS:-}" ]; then
    mkdir -p "$ROTORSWEEP_SLURM_CHECK_LOGS" && cp -r "$w/etc" "$w/log" "$w/submit" "$ROTORSWEEP_SLURM_CHECK_LOGS/" || true
  fi
  if [ -s "$w/run/slurmctld.pid" ]; then
    scancel --quiet --user=root 2> /dev/null || true
    for _ in $(seq 100); do [ -z "$(squeue -h 2> /dev/null)" ] && break; sleep 0.2; done
  fi
  stop_pidfile "$w/run/slurmd.pid"
  stop_pidfile "$w/run/slurmctld.pid"
  stop_pidfile "$w/run/munged.pid"
  # job steps outlive slurmd; any process still running from the folder is ours
  local p
  for p in $(pgrep -f "$w" || true); do kill -9 "$p" 2> /dev/null || true; done
  rm -rf "$w"
}
trap cleanup EXIT

port_pair() { # two free TCP ports on localhost
  python3 -c 'import socket
s=[socket.socket() for _ in range(2)]
[x.bind(("127.0.0.1", 0)) for x in s]
print(*[x.getsockname()[1] for x in s])'
}
read -r ctld_port slurmd_port < <(port_pair)
host="$(hostname -s)"
cpus="$(nproc)"
mem_mb="$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')"
mem_mb=$((mem_mb * 9 / 10))

mungekey -c -k "$w/munge/munge.key"
munged --key-file="$w/munge/munge.key" --socket="$w/run/munge.socket" \
  --pid-file="$w/run/munged.pid" --log-file="$w/log/munged.log" --seed-file="$w/munge/munged.seed" \
  || die "munged did not start: $(tail -1 "$w/log/munged.log" 2> /dev/null)"
munge -S "$w/run/munge.socket" -n | unmunge -S "$w/run/munge.socket" > /dev/null \
  || die "munge -n | unmunge failed on the private munged"

cat > "$SLURM_CONF" << EOF
# single-node check cluster ($0)
ClusterName=rotorsweep-check
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# the private munged; cred_expire also sets how long a requeued job waits (default 120 s)
AuthInfo=socket=$w/run/munge.socket,cred_expire=10
StateSaveLocation=$w/state
SlurmdSpoolDir=$w/spool
SlurmctldPidFile=$w/run/slurmctld.pid
SlurmdPidFile=$w/run/slurmd.pid
SlurmctldLogFile=$w/log/slurmctld.log
SlurmdLogFile=$w/log/slurmd.log
MailProg=/bin/true
# no cgroups: process tracking by /proc, no task binding, no accounting
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# finished jobs, one line each (sacct needs accounting storage: slurmdbd)
JobCompType=jobcomp/filetxt
JobCompLoc=$w/log/jobcomp.log
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld || die "slurmctld did not start: $(grep -i error "$w/log/slurmctld.log" | tail -1)"
slurmd -N "$host" || die "slurmd did not start: $(grep -i error "$w/log/slurmd.log" | tail -1)"
for _ in $(seq 150); do
  [ "$(sinfo -h -o %t 2> /dev/null)" = idle ] && break
  sleep 0.2
done
[ "$(sinfo -h -o %t)" = idle ] || die "node not idle after 30 s: $(sinfo -h -o '%t %E' 2>&1); $(grep -i error "$w/log/slurmd.log" | tail -1)"
say "Slurm $(sinfo -V | cut -d' ' -f2) on $host: $cpus CPUs, RealMemory=$mem_mb MB, ports $ctld_port/$slurmd_port, folder $w"

# --- checks -----------------------------------------------------------------
passed=0
failed=0
check() { # check WHAT COMMAND...: counts the command's success
  local what="$1"
  shift
  if "$@"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
    echo "FAIL: $what"
  fi
}
wait_until() { # wait_until SECONDS COMMAND...: polls every 0.2 s
  local deadline=$((SECONDS + $1))
  shift
  until "$@"; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.2
  done
}
job_gone() { [ -z "$(squeue -h -j "$1" 2> /dev/null)" ]; }
# state of array task JOB_K from the completion log (its last line: a requeued task has two)
task_state() {
  grep " ArrayJobId=$1 ArrayTaskId=$2 " "$w/log/jobcomp.log" 2> /dev/null | tail -1 \
    | sed -n 's/.* JobState=\([A-Z_]*\) .*/\1/p'
}
task_exit() {
  grep " ArrayJobId=$1 ArrayTaskId=$2 " "$w/log/jobcomp.log" 2> /dev/null | tail -1 \
    | sed -n 's/.* ExitCode=\([0-9:]*\) .*/\1/p'
}
states_are() { # states_are JOB STATE K...
  local job="$1" want="$2" k
  shift 2
  for k in "$@"; do
    [ "$(task_state "$job" "$k")" = "$want" ] || { echo "  task ${job}_$k: $(task_state "$job" "$k") ($(task_exit "$job" "$k")), not $want"; return 1; }
  done
}
running() { [ "$(squeue -h -t R -r -j "$1" -o %K 2> /dev/null | grep -cx "$2")" = 1 ]; }
has_part() { compgen -G "$1/baselines/part-s$2-*.parquet" > /dev/null; }
running_with_part() { running "$1" "$2" && has_part "$3" "$2of$4"; }
queued() { squeue -h -r -j "$1" -o %K 2> /dev/null | grep -qx "$2"; }
caught() { running_with_part "$@" || ! queued "$1" "$2"; } # or too late
compare() { "$py" "$root/scripts/compare_datasets.py" "$1" "$2" > "$w/compare.txt" || { cat "$w/compare.txt"; return 1; }; }
check_dataset() { "$py" "$root/scripts/check_dataset.py" "$1" --binary "$bin" > "$w/check.txt" || { tail -5 "$w/check.txt"; return 1; }; }
unique_complete() { # every baseline once in `baselines`, all of the plan
  "$py" - "$1" "$2" << 'EOF'
import sys, polars as pl
b = pl.read_parquet(f"{sys.argv[1]}/baselines/*.parquet")
ok = b.height == int(sys.argv[2]) and b["baseline"].n_unique() == b.height
if not ok:
    print(f"  {b.height} rows, {b['baseline'].n_unique()} distinct baselines, plan {sys.argv[2]}")
sys.exit(0 if ok else 1)
EOF
}
incomplete() {
  "$py" -c 'import sys, polars as pl
n = pl.read_parquet(sys.argv[1] + "/baselines/*.parquet").height
print(f"  {n} of {sys.argv[2]} baselines complete after the kills")
sys.exit(0 if 0 < n < int(sys.argv[2]) else 1)' "$1" "$2"
}
hash_parts() { # SHA-256 of every part of the committed chunks (their `baselines` part is renamed last)
  local t p
  (cd "$1" && for p in baselines/*.parquet; do
    p="${p#baselines/}"
    for t in */; do [ ! -f "$t$p" ] || sha256sum "$t$p"; done
  done | sort -k2)
}
parts_untouched() { (cd "$1" && sha256sum --quiet -c "$2") || { echo "  committed parts changed or lost"; return 1; }; }
cmdline_has() { [ -n "$1" ] && tr '\0' ' ' < "/proc/$1/cmdline" | grep -q -- "$2"; }
rotorsweep_of() { # pid of array task JOB_K's rotorsweep: its batch step (the sbatch execs it)
  local id pid
  id="$(squeue -h -r -j "$1" -o '%K %A' | awk -v k="$2" '$1 == k { print $2 }')"
  pid="$(scontrol listpids "$id" 2> /dev/null | awk '$3 == "batch" { print $1 }' | head -1)"
  [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2> /dev/null)" = rotorsweep ] && echo "$pid"
}
# sbatch of the shipped script, unchanged; tasks get one CPU each, or half the node
cpt=$(((cpus / 2) > 0 ? cpus / 2 : 1))
submit() { (cd "$w/submit" && sbatch --parsable --cpus-per-task="$cpt" "$@" "$sbatch_script" "$spec" "$w/$out") | cut -d';' -f1; }

baselines="$("$bin" plan "$spec" | sed -n 's/^[^:]*: \([0-9]*\) baselines.*/\1/p')"
say "spec sweeps/slurm-check.toml: $baselines baselines"

t0=$SECONDS
"$bin" run "$spec" --out "$w/ref" --quiet
ref="$w/ref/slurm-check"
say "unsharded reference: $((SECONDS - t0)) s"

# 1. the array, throttled, against the unsharded run
t0=$SECONDS
out="array"
job="$(submit --array=0-7%2)"
max_running=0
while ! job_gone "$job"; do
  n="$(squeue -h -t R -r -j "$job" | wc -l)"
  [ "$n" -le "$max_running" ] || max_running="$n"
  [ $((SECONDS - t0)) -lt 900 ] || break
  sleep 0.2
done
say "array $job (0-7%2, --cpus-per-task=$cpt): $((SECONDS - t0)) s, at most $max_running tasks running"
check "array $job finished within 900 s" job_gone "$job"
check "two tasks of --array=0-7%2 at once, never more ($max_running)" test "$max_running" = 2
check "every task of array $job COMPLETED" states_are "$job" COMPLETED 0 1 2 3 4 5 6 7
logs=("$w/submit/rotorsweep-${job}"_[0-7].log)
check "a log rotorsweep-${job}_K.log per task" test "${#logs[@]}" = 8
check "array dataset = unsharded dataset, bit for bit" compare "$w/array/slurm-check" "$ref"
check "check_dataset.py on the array's dataset" check_dataset "$w/array/slurm-check"
check "array dataset: every baseline once" unique_complete "$w/array/slurm-check" "$baselines"

# 2. scancel one task, kill -9 the other, after each has committed a part
t0=$SECONDS
out="kill"
ds="$w/kill/slurm-check"
cpt=1 # one CPU each, so that the tasks outlast their first commit whatever the machine
# sbatch exports the environment: the tasks commit a part every 2 s (not 10 s),
# so each is caught running with a committed part long before it ends
export ROTORSWEEP_FLUSH_SECONDS=2
job="$(submit --array=0-1%2)"
wait_until 300 caught "$job" 1 "$ds" 2 || true
check "task ${job}_1 caught running after its first committed part" running_with_part "$job" 1 "$ds" 2
pid1="$(rotorsweep_of "$job" 1 || true)"
check "task ${job}_1 runs rotorsweep --threads $cpt --shard 1/2 --resume" \
  cmdline_has "$pid1" "--threads $cpt --shard 1/2 --resume"
hash_parts "$ds" > "$w/parts-before-scancel"
scancel "${job}_1"
wait_until 300 caught "$job" 0 "$ds" 2 || true
check "task ${job}_0 caught running after its first committed part" running_with_part "$job" 0 "$ds" 2
pid0="$(rotorsweep_of "$job" 0 || true)"
check "rotorsweep of task ${job}_0 found (scontrol listpids)" test -n "$pid0"
hash_parts "$ds" > "$w/parts-before-kill"
[ -z "$pid0" ] || kill -9 "$pid0"
check "array $job ended" wait_until 120 job_gone "$job"
check "task ${job}_1 CANCELLED" states_are "$job" CANCELLED 1
check "task ${job}_0 FAILED (killed)" states_are "$job" FAILED 0
check "the dataset holds some of the plan, not all" incomplete "$ds" "$baselines"
check "parts committed before scancel untouched" parts_untouched "$ds" "$w/parts-before-scancel"
check "parts committed before kill -9 untouched" parts_untouched "$ds" "$w/parts-before-kill"
say "scancel and kill -9 after the first parts: $((SECONDS - t0)) s"

t0=$SECONDS
# the two ways back, side by side (disjoint shards may run at once)
scontrol requeue "${job}_1"
job2="$(SHARDS=2 submit --array=0)"
wait_until 300 job_gone "$job" || true
wait_until 300 job_gone "$job2" || true
check "requeued task ${job}_1 COMPLETED" states_are "$job" COMPLETED 1
check "resubmitted task ${job2}_0 (SHARDS=2 --array=0) COMPLETED" states_are "$job2" COMPLETED 0
check "requeued task's log keeps the cancelled run's message (--open-mode=append)" \
  grep -q "CANCELLED" "$w/submit/rotorsweep-${job}_1.log"
check "shard 1/2 resumed as run 2" has_part "$ds" "1of2-r002"
check "shard 0/2 resumed as run 2" has_part "$ds" "0of2-r002"
hash_parts "$ds" > "$w/parts-complete"
job3="$(submit --array=0-1%2)"
wait_until 300 job_gone "$job3" || true
check "the same array submitted again (${job3}) COMPLETED" states_are "$job3" COMPLETED 0 1
check "the array submitted again changed no part" cmp -s "$w/parts-complete" <(hash_parts "$ds")
check "parts committed before the kills untouched at the end" parts_untouched "$ds" "$w/parts-before-kill"
check "after the kills: every baseline once" unique_complete "$ds" "$baselines"
check "after the kills: dataset = unsharded dataset, bit for bit" compare "$ds" "$ref"
check "check_dataset.py after the kills" check_dataset "$ds"
check "no temporary part left" test -z "$(find "$ds" -name '*.tmp')"
say "requeue and resubmissions: $((SECONDS - t0)) s"

# a subset of the array without SHARDS is refused, naming the fix
job4="$(submit --array=1)"
wait_until 60 job_gone "$job4" || true
check "--array=1 without SHARDS FAILED with exit code 2" test "$(task_state "$job4" 1) $(task_exit "$job4" 1)" = "FAILED 2:0"
check "--array=1 without SHARDS names SHARDS" grep -q "set SHARDS=N" "$w/submit/rotorsweep-${job4}_1.log"

# 3. stop what we started
pids="$(cat "$w/run/slurmd.pid" "$w/run/slurmctld.pid" "$w/run/munged.pid")"
folder="$w"
cleanup
gone() { local p; for p in $pids; do ! kill -0 "$p" 2> /dev/null || return 1; done; }
check "slurmd, slurmctld and munged stopped" gone
check "no process left from the cluster's folder" test -z "$(pgrep -f "$folder" || true)"
check "the cluster's folder removed" test ! -e "$folder"

echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
exit
}
