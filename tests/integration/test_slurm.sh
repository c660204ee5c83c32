#!/usr/bin/env bash
# scripts/slurm-bench on a real one-node Slurm cluster started here: munged with its own key and
# socket, slurmctld and slurmd with a slurm.conf of their own, every file in one temporary
# directory, localhost only. A small experiment runs in 2 shards as a job array, the dependent job
# merges them, and the merged database must equal a one-process `pretouch bench` of the same
# experiment (trial, iteration and probe rows without times). Every daemon started here is
# stopped on exit, whatever happened.
#   PRETOUCH=build/bin/pretouch COMPARE=build/bin/compare_results SRC=. \
#     bash tests/integration/test_slurm.sh
# Exit 0 pass, 1 fail, 77 skip (CTest's SKIP_RETURN_CODE; the reason is printed).
set -euo pipefail

: "${PRETOUCH:?set PRETOUCH to the pretouch command}"
: "${COMPARE:?set COMPARE to the compare_results helper}"
: "${SRC:?set SRC to the source tree}"
SRC=$(cd "$SRC" && pwd)
# The test runs commands from other directories.
PRETOUCH=$(realpath "$PRETOUCH") COMPARE=$(realpath "$COMPARE")

# The daemons live in sbin, which a login shell's PATH may lack.
PATH=$PATH:/usr/sbin:/sbin
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
step() { echo "-- $* ($((SECONDS - t0)) s)"; }
t0=$SECONDS
# Every wait below ends by this deadline, well inside CTest's TIMEOUT (360 s), so the clean-up
# always runs: a test killed by CTest would leave the daemons it started behind.
deadline=$((t0 + 250))

# slurmd starts each job as the user who submitted it, which needs root; CI runs tests as root.
[[ $(id -u) -eq 0 ]] || skip "needs root (slurmd runs jobs as their user; SlurmUser=root here)"
for tool in munged munge unmunge slurmctld slurmd sbatch scontrol sinfo squeue scancel; do
  command -v "$tool" >/dev/null ||
    skip "$tool not found: install Debian slurm-wlm and munge (scripts/setup lists them)"
done

tmp=$(mktemp -d /tmp/pretouch_slurm.XXXXXX)
# munged refuses a socket directory that others cannot traverse; the key stays private below.
chmod 755 "$tmp"
mkdir -p "$tmp"/{munge,state,spool,log,work}
# Every process started below (daemons, jobs and what they start) carries this in its
# environment or, like slurmstepd (which clears its environment), runs in this directory: the
# clean-up finds exactly those and nothing else.
export PRETOUCH_SLURM_TEST_DIR=$tmp
export SLURM_CONF=$tmp/slurm.conf

ours() {  # pids of the live processes started by this test
  local f p stat rest found=() self=$BASHPID
  # One grep and one find over /proc (a loop of commands per process takes many seconds).
  mapfile -t found < <(
    grep -lxzsF "PRETOUCH_SLURM_TEST_DIR=$tmp" /proc/[0-9]*/environ
    find /proc/[0-9]*/cwd -maxdepth 0 \( -lname "$tmp" -o -lname "$tmp/*" -o -lname "$tmp *" \) \
      2>/dev/null)
  for f in "${found[@]}"; do
    p=${f#/proc/} p=${p%%/*}
    read -r stat 2>/dev/null <"/proc/$p/stat" || continue
    rest=${stat##*) }  # the fields after the command's name, which may hold spaces
    set -- $rest       # $1 state, $2 parent
    # Not this shell, nor the helpers of this function, nor a process ended but not yet reaped.
    [[ $p == "$$" || $p == "$self" || $2 == "$self" || $1 == Z ]] && continue
    echo "$p"
  done | sort -u
}

wait_gone() {  # wait_gone SECONDS PID...: whether every PID ended in time
  local deadline=$((SECONDS + $1)) p alive
  shift
  while :; do
    alive=0
    for p in "$@"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [[ $alive -eq 0 ]] && return 0
    [[ $SECONDS -ge $deadline ]] && return 1
    sleep 0.2
  done
}

pidof_file() { [[ -s "$1" ]] && cat "$1" || true; }

show_logs() {
  local f
  for f in "$tmp"/log/*.log "$tmp"/munge/munged.log "$tmp"/work/{out,bad}/logs/*.log; do
    [[ -f "$f" ]] || continue
    echo "==== ${f#"$tmp"/} (last 30 lines)"
    tail -n 30 "$f"
  done
}

cleanup() {
  local rc=$? pids p
  set +e
  trap - EXIT
  [[ $rc -ne 0 && $rc -ne 77 ]] && show_logs
  pids=$(pidof_file "$tmp/slurmctld.pid") p=$(pidof_file "$tmp/slurmd.pid")
  # Only a live controller is asked (a client waits long for one that is not there): jobs first,
  # so no job step outlives slurmd, then both Slurm daemons.
  if [[ -n "$pids" ]] && kill -0 "$pids" 2>/dev/null; then
    timeout 10 scancel --full --quiet --user root >/dev/null 2>&1
    local until=$((SECONDS + 20))  # KillWait (5 s) and then some
    while [[ $SECONDS -lt $until && -n $(timeout 5 squeue -h -o %i 2>/dev/null) ]]; do sleep 0.2; done
    timeout 10 scontrol shutdown >/dev/null 2>&1
  fi
  wait_gone 15 $pids $p || kill -TERM $pids $p 2>/dev/null
  wait_gone 5 $pids $p || kill -KILL $pids $p 2>/dev/null
  p=$(pidof_file "$tmp/munge/munged.pid")
  if [[ -n "$p" ]]; then
    munged --stop --socket="$tmp/munge/munge.socket" >/dev/null 2>&1 || kill -TERM "$p" 2>/dev/null
    wait_gone 10 "$p" || kill -KILL "$p" 2>/dev/null
  fi
  # Whatever else carries this test's mark (a job step, a trial) must not outlive the test.
  pids=$(ours)
  if [[ -n "$pids" ]]; then
    echo "FAIL: processes left behind, killed: $(for p in $pids; do tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null; echo "($p);"; done)"
    kill -KILL $pids 2>/dev/null
    wait_gone 5 $pids
    [[ $rc -eq 0 ]] && rc=1
  fi
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 1' INT TERM  # interrupted or killed politely: still clean up

# --- the experiment: 2 scenes x 2 variants; the file says 3 trials, the command line 2, so the
# count of rows also shows that extra arguments reach every shard.
exp=$tmp/work/slurm_small.yaml
cat >"$exp" <<EOF
name: slurm_small
seed: 5
trials: 3
scenes:
  - $SRC/configs/scenes/juice_bottle.yaml
  - $SRC/configs/scenes/box.yaml
variants:
  - name: default
    config: $SRC/configs/default.yaml
  - name: no_probes
    config: $SRC/configs/default.yaml
    set: [loop.max_probes=0]
EOF
expected_trials=8

step "one-process reference run"
timeout 90 "$PRETOUCH" bench "$exp" --trials 2 --jobs 2 --out "$tmp/work/reference.db" \
  >"$tmp/log/reference.log" 2>&1 || { cat "$tmp/log/reference.log"; fail "the reference run failed"; }
[[ $("$COMPARE" --trials "$tmp/work/reference.db") -eq $expected_trials ]] ||
  fail "the reference run holds $("$COMPARE" --trials "$tmp/work/reference.db") trials, not $expected_trials"

# --- munge: a key and a socket of our own, so a system munged (or none) does not matter.
step "munged"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
timeout 20 munged --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
  --seed-file="$tmp/munge/munged.seed" || fail "munged did not start"
timeout 10 munge -S "$tmp/munge/munge.socket" -n </dev/null |
  timeout 10 unmunge -S "$tmp/munge/munge.socket" >/dev/null ||
  fail "munge cannot encode and decode a credential on its own socket"

# --- slurm.conf: one node (this machine, as localhost) in one partition; two free ports.
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
port=""
for _ in $(seq 1 50); do
  p=$((20000 + RANDOM % 30000))
  if port_free "$p" && port_free $((p + 1)); then port=$p; break; fi
done
[[ -n "$port" ]] || fail "no two free TCP ports on localhost"
# The node as slurmd sees this machine (CPUs, sockets, cores, threads), under the name localhost;
# memory left out, since it varies a little from one start to the next.
hw=$(timeout 20 slurmd -C 2>/dev/null | sed -n -E '1s/^NodeName=[^ ]+ //p' |
  sed -E 's/ ?RealMemory=[0-9]+//')
[[ "$hw" == CPUs=* ]] || hw="CPUs=$(nproc)"
cat >"$SLURM_CONF" <<EOF
ClusterName=pretouchtest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MailProg=/bin/true
# A cancelled job's processes get SIGKILL 5 s after SIGTERM (not 30): the clean-up waits for that.
KillWait=5
# A node whose layout differs from what slurmd detects is not drained (the fallback above).
SlurmdParameters=config_overrides
NodeName=localhost NodeAddr=127.0.0.1 $hw State=UNKNOWN
PartitionName=pretouch Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF

step "slurmctld and slurmd (ports $port, $((port + 1)); $hw)"
timeout 30 slurmctld -f "$SLURM_CONF" || fail "slurmctld did not start"
timeout 30 slurmd -f "$SLURM_CONF" -N localhost || fail "slurmd did not start"
state=""
for _ in $(seq 1 150); do  # up to 30 s
  state=$(timeout 5 sinfo -h -n localhost -o %T 2>/dev/null || true)
  [[ "$state" == idle ]] && break
  sleep 0.2
done
[[ "$state" == idle ]] || fail "the node is '${state:-unknown}', not idle, 30 s after slurmd started"

step "scripts/slurm-bench in 2 shards"
out=$tmp/work/out
submitted=$(cd "$tmp/work" && timeout 60 "$SRC/scripts/slurm-bench" --outdir "$out" \
  --pretouch "$PRETOUCH" "$exp" 2 --trials 2) || { echo "$submitted"; fail "slurm-bench failed"; }
echo "$submitted"
array=$(sed -n 's/^shards: job array \([0-9]*\) .*/\1/p' <<<"$submitted")
merge=$(sed -n 's/^merge: *job \([0-9]*\),.*/\1/p' <<<"$submitted")
[[ -n "$array" && -n "$merge" ]] || fail "slurm-bench printed no job ids"
grep -qF "$out/all.db" <<<"$submitted" || fail "slurm-bench does not say where the results go"

step "waiting for the merge job $merge"
job_state=""
while [[ $SECONDS -lt $deadline ]]; do
  job_state=$(timeout 10 scontrol show job "$merge" 2>/dev/null |
    sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' || true)
  case "$job_state" in
    COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE) break ;;
  esac
  sleep 0.2
done
[[ "$job_state" == COMPLETED ]] ||
  fail "the merge job is '${job_state:-unknown}', not COMPLETED, $((SECONDS - t0)) s into the test"

step "checking the results"
# The merge must have started only after every shard ended (afterok on the whole array).
job_times() {  # job_times JOB KEY: the KEY=time values of the job (of each task of an array)
  timeout 10 scontrol show job "$1" | grep -o "$2=[0-9T:-]*" | cut -d= -f2
}
last_shard_end=$(job_times "$array" EndTime | sort | tail -1)
merge_start=$(job_times "$merge" StartTime)
[[ $(job_times "$array" EndTime | wc -l) -eq 2 ]] || fail "the array job $array does not have 2 tasks"
[[ -n "$merge_start" && ! "$merge_start" < "$last_shard_end" ]] ||
  fail "the merge started at $merge_start, before the last shard ended ($last_shard_end)"
for i in 1 2; do
  [[ -f "$out/logs/shard_$i.log" ]] || fail "no log of array task $i"
  grep -q "^shard $i/2 of slurm_small" "$out/logs/shard_$i.log" || fail "task $i did not run shard $i/2"
  n=$("$COMPARE" --trials "$out/shard_$i.db")
  # Each shard holds a part: a split that put everything in one shard would pass the merge.
  [[ $n -gt 0 && $n -lt $expected_trials ]] || fail "shard $i holds $n of $expected_trials trials"
done
[[ -f "$out/all.db" ]] || fail "the merge job completed without $out/all.db"
# The merge writes all.db.partial and renames it: nothing of it (its write-ahead log above all,
# which would then lie beside no database) may be left. (all.db's own -wal and -shm may be there:
# the report's reader makes them.)
for f in "$out"/all.db.partial*; do
  [[ ! -e "$f" ]] || fail "the merge left $f behind"
done
"$COMPARE" "$out/all.db" "$tmp/work/reference.db" ||
  fail "the merged database differs from the one-process run"
# As the merge job decides: a build with `pretouch report` prints that command's usage line.
if help=$("$PRETOUCH" report --help 2>&1) && grep -qE '^Usage: [^ ]+ report( |$)' <<<"$help"; then
  [[ -f "$out/report/index.html" ]] || fail "'pretouch report' exists, but no $out/report/index.html"
else
  grep -q "report: skipped" "$out/logs/merge.log" || fail "the merge log does not say the report was skipped"
fi

# A shard that fails (here: a misspelt --set, exit 2 before any trial) must cancel the merge
# rather than leave it pending forever, and no all.db may appear.
step "a failing shard cancels the merge"
bad=$tmp/work/bad
submitted=$(cd "$tmp/work" && timeout 60 "$SRC/scripts/slurm-bench" --outdir "$bad" \
  --pretouch "$PRETOUCH" "$exp" 2 --trials 2 --set loop.max_probs=1) ||
  { echo "$submitted"; fail "slurm-bench failed"; }
merge=$(sed -n 's/^merge: *job \([0-9]*\),.*/\1/p' <<<"$submitted")
job_state=""
while [[ $SECONDS -lt $deadline ]]; do
  job_state=$(timeout 10 scontrol show job "$merge" 2>/dev/null |
    sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' || true)
  [[ "$job_state" == PENDING || "$job_state" == RUNNING || -z "$job_state" ]] || break
  sleep 0.2
done
[[ "$job_state" == CANCELLED ]] || fail "after a failed shard the merge job is '${job_state:-unknown}', not CANCELLED"
grep -q "max_probs" "$bad/logs/shard_1.log" || fail "the shard's log does not show why it failed"
[[ ! -e "$bad/all.db" ]] || fail "an all.db appeared although a shard failed"
step "passed"
