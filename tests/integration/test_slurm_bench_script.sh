#!/usr/bin/env bash
# scripts/slurm-bench without a cluster: stand-ins for sbatch and scancel record what they were
# asked, a stand-in for pretouch records its arguments, and the job scripts the tool writes are
# run by hand as Slurm would run them. Checks the command line's errors, the two submissions
# (the array, the merge after it), the quoting of paths with spaces, and that nothing is
# overwritten.
#   SRC=. bash tests/integration/test_slurm_bench_script.sh
set -euo pipefail
: "${SRC:?set SRC to the source tree}"
tool=$(cd "$SRC" && pwd)/scripts/slurm-bench

tmp=$(mktemp -d /tmp/pretouch_slurm_script.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# sbatch: logs its arguments one per line, then a blank line; prints job ids 101, 102, ... (or
# fails on the call numbered $FAIL_CALL).
mkdir -p "$tmp/bin" "$tmp/work dir"
cat >"$tmp/bin/sbatch" <<'EOF'
#!/usr/bin/env bash
n=$(( $(cat "$FAKE/calls" 2>/dev/null || echo 0) + 1 ))
echo "$n" >"$FAKE/calls"
printf '%s\n' "$@" >>"$FAKE/sbatch.log"; echo >>"$FAKE/sbatch.log"
[[ "$n" == "${FAIL_CALL:-}" ]] && { echo "sbatch: error: Batch job submission failed" >&2; exit 1; }
echo "$((100 + n));cluster"
EOF
cat >"$tmp/bin/scancel" <<'EOF'
#!/usr/bin/env bash
echo "$*" >>"$FAKE/scancel.log"
EOF
# pretouch: records its arguments; `bench merge ... -o FILE` writes FILE. Without
# FAKE_REPORT=1 it has no report command and, like the real one then, answers `report --help`
# with its general help and exit 0; with it, `report DB -o DIR` writes DIR/index.html.
cat >"$tmp/bin/pretouch" <<'EOF'
#!/usr/bin/env bash
printf '%s\n' "$@" >>"$FAKE/pretouch.log"; echo >>"$FAKE/pretouch.log"
if [[ "$1 $2" == "bench merge" ]]; then for a; do [[ $prev == -o ]] && : >"$a"; prev=$a; done; fi
if [[ "$1" == report && "${FAKE_REPORT:-}" != 1 ]]; then
  printf 'pretouch: grasp\nUsage: %s [OPTIONS] SUBCOMMAND\n\nSubcommands:\n  bench  Run\n' "$0"
elif [[ "$1 $2" == "report --help" ]]; then
  printf 'Write a report\nUsage: %s report [OPTIONS] results\n' "$0"
elif [[ "$1" == report ]]; then
  mkdir -p "$4" && echo "<html>" >"$4/index.html"
fi
exit 0
EOF
chmod +x "$tmp"/bin/*
export PATH="$tmp/bin:$PATH" FAKE=$tmp
exp="$tmp/work dir/my exp.yaml"
printf 'name: tiny  # a comment\nseed: 1\ntrials: 1\n' >"$exp"
run() {  # run ARGS...: the tool's exit status in $rc, its output in $out
  set +e
  out=$(cd "$tmp/work dir" && "$tool" --pretouch "$tmp/bin/pretouch" "$@" 2>&1)
  rc=$?
  set -e
}
expect_error() {  # expect_error TEXT ARGS...: exit 2 with TEXT in the message, nothing submitted
  local text=$1
  shift
  rm -f "$tmp/calls"
  run "$@"
  [[ $rc -eq 2 ]] || fail "'$*' exited $rc, not 2: $out"
  grep -qF -- "$text" <<<"$out" || fail "'$*' did not say '$text': $out"
  [[ ! -e "$tmp/calls" ]] || fail "'$*' submitted a job"
}

run --help
[[ $rc -eq 0 && "$out" == *--outdir* && "$out" == *--shard* ]] || fail "--help: $rc $out"
expect_error "expected EXPERIMENT.yaml and the number of shards" "$exp"
expect_error "N = '0'" "$exp" 0
expect_error "N = 'two'" "$exp" two
expect_error "no such experiment file" "$tmp/none.yaml" 2
expect_error "sets --out and --shard" "$exp" 2 --out x.db
expect_error "sets --out and --shard" "$exp" 2 --shard=1/2
expect_error "--cpus-per-task 'x'" --cpus-per-task x "$exp" 2
expect_error "unknown option '--nope'" --nope "$exp" 2
expect_error "--outdir needs a value" "$exp" 2 --outdir

# A submission: the default OUTDIR is out/slurm/<the experiment's name:>, under the current
# directory; extra arguments go to every shard.
rm -f "$tmp/calls"
run --cpus-per-task 2 "$exp" 3 --trials 4 --set 'loop.max_probes=0' --record-failures "fails dir"
[[ $rc -eq 0 ]] || fail "submission exited $rc: $out"
outdir="$tmp/work dir/out/slurm/tiny"
grep -q "^shards: job array 101 (tasks 1-3)" <<<"$out" || fail "no array job id: $out"
grep -q "^merge:  job 102, after every shard succeeded, into $outdir/all.db" <<<"$out" ||
  fail "no merge job id or path: $out"
mapfile -t first < <(awk 'BEGIN {RS=""} NR == 1' "$tmp/sbatch.log")
mapfile -t second < <(awk 'BEGIN {RS=""} NR == 2' "$tmp/sbatch.log")
has() {  # has WORD ARGS...: whether WORD is one of ARGS
  local w=$1
  shift
  for a; do [[ "$a" == "$w" ]] && return 0; done
  return 1
}
has 1-3 "${first[@]}" && has "$outdir/shard.sbatch" "${first[@]}" && has 2 "${first[@]}" ||
  fail "the array submission: ${first[*]}"
has afterok:101 "${second[@]}" && has --kill-on-invalid-dep=yes "${second[@]}" &&
  has "$outdir/merge.sbatch" "${second[@]}" || fail "the merge submission: ${second[*]}"

# Task 2 as Slurm runs it: shard 2/3 into OUTDIR/shard_2.db, --jobs from --cpus-per-task, and
# the extra arguments, every path with its space intact.
(cd "$tmp" && SLURM_ARRAY_TASK_ID=2 SLURM_JOB_ID=103 bash "$outdir/shard.sbatch" >/dev/null)
mapfile -t args < <(awk 'BEGIN {RS=""} {last = $0} END {print last}' "$tmp/pretouch.log")
expected=(bench "$exp" --jobs 2 --trials 4 --set loop.max_probes=0 --record-failures "fails dir"
  --shard 2/3
  --out "$outdir/shard_2.db")
[[ "${args[*]}" == "${expected[*]}" && ${#args[@]} -eq ${#expected[@]} ]] ||
  fail "task 2 ran: ${args[*]} (expected ${expected[*]})"
! (bash "$outdir/shard.sbatch" >/dev/null 2>&1) || fail "the shard script ran outside an array"

# The merge job: all three shards into all.db (complete, under its final name), report skipped.
log=$(cd "$tmp" && bash "$outdir/merge.sbatch")
[[ -f "$outdir/all.db" && ! -e "$outdir/all.db.partial" ]] || fail "merge: no all.db: $log"
grep -q "report: skipped" <<<"$log" || fail "merge without a report command: $log"
[[ ! -e "$outdir/report" ]] || fail "a report without a report command"
mapfile -t args < <(awk 'BEGIN {RS=""} /^bench\nmerge/ {last = $0} END {print last}' "$tmp/pretouch.log")
expected=(bench merge "$outdir/shard_1.db" "$outdir/shard_2.db" "$outdir/shard_3.db" -o all.db.partial)
[[ "${args[*]}" == "${expected[*]}" && ${#args[@]} -eq ${#expected[@]} ]] ||
  fail "merge ran: ${args[*]}"

# With a report command, the merge job writes the report of all.db into OUTDIR/report/, linking
# the failed trials the shards recorded (--record-failures, made absolute).
rm -f "$outdir/all.db"
log=$(cd "$tmp" && FAKE_REPORT=1 bash "$outdir/merge.sbatch")
[[ -f "$outdir/report/index.html" ]] || fail "merge with a report command wrote no report: $log"
mapfile -t args < <(awk 'BEGIN {RS=""} {last = $0} END {print last}' "$tmp/pretouch.log")
expected=(report all.db -o report --records "$tmp/work dir/fails dir")
[[ "${args[*]}" == "${expected[*]}" && ${#args[@]} -eq ${#expected[@]} ]] ||
  fail "the report ran as: ${args[*]}"

# Results there already: refused, untouched, unless --resume (shards go on) or --force.
echo keep >"$outdir/all.db"
expect_error "--resume" "$exp" 3
[[ $(cat "$outdir/all.db") == keep ]] || fail "a refused submission touched all.db"
run --resume "$exp" 3
[[ $rc -eq 0 && $(cat "$outdir/all.db") == keep ]] || fail "--resume: $rc $out"
grep -q -- "--resume" "$outdir/shard.sbatch" || fail "--resume did not reach the shards"
run --force "$exp" 3
[[ $rc -eq 0 && ! -e "$outdir/all.db" ]] || fail "--force did not clear the old results: $rc $out"

# sbatch refusing the merge: exit 1, and the array it had accepted is cancelled.
rm -f "$tmp/calls" "$tmp/scancel.log"
export FAIL_CALL=2
run --outdir "$tmp/other" "$exp" 2
unset FAIL_CALL
[[ $rc -eq 1 ]] || fail "a failed merge submission exited $rc: $out"
grep -q "Batch job submission failed" <<<"$out" || fail "sbatch's error not shown: $out"
[[ $(cat "$tmp/scancel.log" 2>/dev/null) == 101 ]] || fail "the array was not cancelled"
echo "slurm-bench script: all checks passed"
