#!/usr/bin/env bash
# selftest.sh - end-to-end check of slurm_local.sh and of the submission pattern a Slurm sweep
# uses: a job array writing one file per task, plus a merge job that depends on it (afterok).
#
# Usage: selftest.sh [STATE_DIR]
#   STATE_DIR defaults to ${TMPDIR:-/tmp}/slurm-local-selftest. A fixed default means a rerun
#   after an aborted (even SIGKILLed) run finds and stops the daemons that run left behind.
#
# Exit status: 0 pass, 1 fail, 77 skip (Slurm cannot be started in this environment).
#
# Checks:
#   1. start brings the node to idle;
#   2. a 4-task array (throttled to 2 at a time) submitted with --parsable from another directory
#      runs in --chdir, sees the submitter's environment and SLURM_ARRAY_{JOB,TASK}_ID, and writes
#      its logs to the %A_%a pattern; a job depending on it with afterok runs after all tasks
#      completed and concatenates their files; the merged file has exactly the expected content;
#   3. when an array task fails, the afterok job is cancelled rather than left pending, and
#      `slurm_local.sh wait` reports failure promptly for both;
#   4. stop leaves no daemon behind (also on failure, via the EXIT trap).

set -euo pipefail

# Submission defaults from the caller's environment (SBATCH_PARTITION, SLURM_CONF, ...) must not
# leak into the test; the harness's own SLURM_LOCAL_* settings stay.
while read -r var; do
    unset "$var"
done < <(compgen -e | grep -E '^(SBATCH|SLURM)_' | grep -v '^SLURM_LOCAL_' || true)

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
HARNESS="$HERE/slurm_local.sh"
STATE_DIR=$(realpath -m -- "${1:-${TMPDIR:-/tmp}/slurm-local-selftest}")
WORK=""
JOB_TIMEOUT=60 # seconds; the jobs below need a few seconds on an idle machine

say() { printf 'selftest: %s\n' "$*" >&2; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

# Show what helps to diagnose a failure: daemon logs and job outputs.
dump_logs() {
    local f
    for f in "$STATE_DIR"/log/slurmctld.log "$STATE_DIR"/log/slurmd.log "$WORK"/logs/*; do
        [[ -f "$f" ]] || continue
        say "--- last lines of $f"
        tail -n 20 "$f" | sed 's/^/    /' >&2
    done
}

fail() {
    say "FAIL: $*"
    dump_logs
    exit 1
}

cleanup() {
    local rc=$?
    trap - EXIT
    if ! "$HARNESS" stop "$STATE_DIR"; then
        say "FAIL: stopping the cluster failed"
        rc=1
    fi
    [[ -n "$WORK" ]] && rm -rf "$WORK"
    exit "$rc"
}
trap cleanup EXIT
trap 'say "interrupted"; exit 1' INT TERM HUP

# submit ARGS...: sbatch --parsable ARGS, print the job id (--parsable prints "id[;cluster]").
submit() {
    local out
    out=$(sbatch --parsable "$@") || fail "sbatch $* failed"
    out=${out%%;*}
    [[ "$out" =~ ^[0-9]+$ ]] || fail "sbatch printed '$out' instead of a job id"
    printf '%s' "$out"
}

t_all=$(now)

# ---- 1. start ---------------------------------------------------------------------------------
t_start=$(now)
rc=0
"$HARNESS" start "$STATE_DIR" || rc=$?
case "$rc" in
0) ;;
77)
    say "SKIP: Slurm cannot be started in this environment"
    exit 77
    ;;
*) fail "slurm_local.sh start failed with status $rc" ;;
esac
say "cluster idle after $(elapsed "$t_start")s"
# shellcheck source=/dev/null
source "$STATE_DIR/env.sh"

# Inside STATE_DIR, so that a rerun also clears what an aborted run left behind.
WORK="$STATE_DIR/selftest"
rm -rf "$WORK"
mkdir -p "$WORK/logs" "$WORK/parts" # sbatch does not create the directories of --output files

# The array task and the merge step, as a sweep generator would write them.
cat >"$WORK/array.sbatch" <<'EOF'
#!/bin/bash
#SBATCH --job-name=selftest-array
#SBATCH --output=logs/array_%A_%a.out
#SBATCH --time=5
#SBATCH --mem=64M
#SBATCH --partition=debug
set -euo pipefail
# Task 2 fails on request, to check that afterok blocks the merge.
if [[ "${SELFTEST_FAIL_TASK:-}" == "$SLURM_ARRAY_TASK_ID" ]]; then
    echo "failing on purpose" >&2
    exit 3
fi
printf 'task %s of array %s token %s\n' \
    "$SLURM_ARRAY_TASK_ID" "$SLURM_ARRAY_JOB_ID" "$SELFTEST_TOKEN" \
    >"parts/part_$SLURM_ARRAY_TASK_ID.txt"
EOF
cat >"$WORK/merge.sbatch" <<'EOF'
#!/bin/bash
#SBATCH --job-name=selftest-merge
#SBATCH --output=logs/merge_%j.out
#SBATCH --time=5
set -euo pipefail
cat parts/part_0.txt parts/part_1.txt parts/part_2.txt parts/part_3.txt >merged.txt
EOF

# ---- 2. array + afterok merge ------------------------------------------------------------------
t_jobs=$(now)
export SELFTEST_TOKEN="tok$$"
cd / # submit from elsewhere: the jobs must run in --chdir
array=$(submit --chdir="$WORK" --array=0-3%2 "$WORK/array.sbatch")
merge=$(submit --chdir="$WORK" --dependency="afterok:$array" "$WORK/merge.sbatch")
say "submitted array $array and merge $merge"

"$HARNESS" wait "$merge" "$JOB_TIMEOUT" || fail "merge job $merge did not complete"
"$HARNESS" wait "$array" 10 || fail "array job $array did not complete"

expected=""
for task in 0 1 2 3; do
    expected+="task $task of array $array token $SELFTEST_TOKEN"$'\n'
    [[ -f "$WORK/logs/array_${array}_$task.out" ]] ||
        fail "no log file logs/array_${array}_$task.out (pattern %A_%a)"
done
[[ -f "$WORK/merged.txt" ]] || fail "merge job did not write merged.txt"
actual=$(cat "$WORK/merged.txt"; echo x) # keep trailing newlines
actual=${actual%x}
if [[ "$actual" != "$expected" ]]; then
    say "expected merged.txt:"
    printf '%s' "$expected" | sed 's/^/    /' >&2
    say "actual merged.txt:"
    printf '%s' "$actual" | sed 's/^/    /' >&2
    fail "merged.txt has the wrong content"
fi
say "array + merge completed with the expected output after $(elapsed "$t_jobs")s"

# ---- 3. a failing task blocks the merge --------------------------------------------------------
t_fail=$(now)
rm -f "$WORK/merged.txt"
bad_array=$(SELFTEST_FAIL_TASK=2 submit --chdir="$WORK" --array=0-3 "$WORK/array.sbatch")
bad_merge=$(submit --chdir="$WORK" --dependency="afterok:$bad_array" "$WORK/merge.sbatch")
rc=0
"$HARNESS" wait "$bad_merge" "$JOB_TIMEOUT" 2>/dev/null || rc=$?
[[ "$rc" == 1 ]] || fail "wait for the blocked merge job $bad_merge returned $rc, expected 1"
rc=0
"$HARNESS" wait "$bad_array" 10 2>/dev/null || rc=$?
[[ "$rc" == 1 ]] || fail "wait for the failing array $bad_array returned $rc, expected 1"
[[ ! -e "$WORK/merged.txt" ]] || fail "the merge job ran although an array task failed"
say "failing task cancelled the dependent merge after $(elapsed "$t_fail")s"

# ---- 4. stop -----------------------------------------------------------------------------------
t_stop=$(now)
daemons=()
for f in slurmctld slurmd munged; do
    if [[ -r "$STATE_DIR/run/$f.pid" ]]; then
        daemons+=("$(<"$STATE_DIR/run/$f.pid"):$f")
    fi
done
trap - EXIT
"$HARNESS" stop "$STATE_DIR" || fail "stopping the cluster failed"
rm -rf "$WORK"
for d in "${daemons[@]}"; do
    # A daemon counts as gone once it is a zombie (waiting to be reaped by init).
    if [[ -r "/proc/${d%%:*}/stat" && "$(cat "/proc/${d%%:*}/comm" 2>/dev/null)" == "${d#*:}" ]] &&
        ! grep -q ') Z ' "/proc/${d%%:*}/stat" 2>/dev/null; then
        fail "${d#*:} (pid ${d%%:*}) is still running after stop"
    fi
done
say "stopped after $(elapsed "$t_stop")s"
say "PASS in $(elapsed "$t_all")s"
