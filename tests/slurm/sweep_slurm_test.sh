#!/usr/bin/env bash
# sweep_slurm_test.sh - `epinet sweep --slurm --submit` on a real (private, single-node) Slurm:
# a 4-shard sweep of the linear point mass is submitted as a job array (throttled to 2 tasks at a
# time) plus a merge job with --dependency=afterok; once the merge job completed, its runs.csv
# and summary.csv must be byte-identical to those of a single-process `epinet sweep` of the
# same grid. The daemons this script started are stopped again, also on failure.
#
# Usage: sweep_slurm_test.sh EPINET [STATE_DIR]
# Exit status: 0 pass, 1 fail, 77 skip (Slurm cannot be started here: slurm_local.sh says why).
set -euo pipefail

# Submission defaults of the caller's environment must not leak into the test.
while read -r var; do
    unset "$var"
done < <(compgen -e | grep -E '^(SBATCH|SLURM)_' | grep -v '^SLURM_LOCAL_' || true)

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
HARNESS="$HERE/slurm_local.sh"
[[ $# -ge 1 ]] || { echo "usage: sweep_slurm_test.sh EPINET [STATE_DIR]" >&2; exit 2; }
EPINET=$(realpath -- "$1")
STATE_DIR=$(realpath -m -- "${2:-${TMPDIR:-/tmp}/epinet-sweep-slurm}")
WORK="$STATE_DIR/sweep"
T0=$SECONDS

say() { printf 'sweep_slurm_test: %s\n' "$*" >&2; }
fail() {
    say "FAIL: $*"
    for f in "$WORK"/run/slurm/logs/* "$STATE_DIR"/log/slurmctld.log; do
        [[ -f "$f" ]] || continue
        say "--- last lines of $f"
        tail -n 15 "$f" | sed 's/^/    /' >&2
    done
    exit 1
}
cleanup() {
    local rc=$?
    trap - EXIT
    "$HARNESS" stop "$STATE_DIR" || { say "FAIL: stopping the cluster failed"; rc=1; }
    rm -rf "$WORK"
    exit "$rc"
}

rc=0
"$HARNESS" start "$STATE_DIR" || rc=$?
trap cleanup EXIT
case "$rc" in
0) ;;
77)
    say "SKIP: Slurm cannot be started in this environment (see slurm_local.sh's message above)"
    exit 77
    ;;
*) fail "slurm_local.sh start failed with status $rc" ;;
esac
# shellcheck source=/dev/null
source "$STATE_DIR/env.sh"
say "cluster up after $((SECONDS - T0)) s"

rm -rf "$WORK"
mkdir -p "$WORK"
cat >"$WORK/grid.json" <<'GRID'
{"base": {"plant": "pointmass", "max_iter": 20}, "T_per_p": 2, "seeds": 2, "seed": 3,
 "axes": [{"n": [2, 3, 4, 5]}, {"sigma2": [0.01, 0.1]}]}
GRID
"$EPINET" sweep "$WORK/grid.json" --out "$WORK/single" --jobs 1 --quiet --no-plot ||
    fail "the single-process sweep failed"

# Submitted from another directory: the scripts use absolute paths only.
out=$(cd / && "$EPINET" sweep "$WORK/grid.json" --out "$WORK/run" --slurm --submit --shards 4 --throttle 2 \
    --cpus 1 --mem 256M --time 5) || fail "epinet sweep --slurm --submit failed"
printf '%s\n' "$out" | sed 's/^/    /' >&2
array=$(sed -n 's/.*array job \([0-9][0-9]*\) .*/\1/p' <<<"$out")
merge=$(sed -n 's/.*merge job \([0-9][0-9]*\) .*/\1/p' <<<"$out")
[[ -n "$array" && -n "$merge" ]] || fail "no job ids in the output of --submit"
grep -q -- '--array=1-4%2' "$WORK/run/slurm/array.sbatch" || fail "array.sbatch lacks --array=1-4%2"

"$HARNESS" wait "$merge" 90 || fail "merge job $merge did not complete"
"$HARNESS" wait "$array" 10 || fail "array job $array did not complete"
for k in 1 2 3 4; do
    [[ -f "$WORK/run/shards/$k/manifest.json" ]] || fail "shard $k wrote no manifest"
done
cmp "$WORK/single/runs.csv" "$WORK/run/merged/runs.csv" || fail "merged runs.csv differs from the single-process sweep"
cmp "$WORK/single/summary.csv" "$WORK/run/merged/summary.csv" || fail "merged summary.csv differs"
rows=$(($(wc -l <"$WORK/run/merged/runs.csv") - 1))
[[ "$rows" == 16 ]] || fail "merged runs.csv has $rows runs, expected 16"
say "PASS in $((SECONDS - T0)) s: 16 runs in 4 array tasks + merge, runs.csv and summary.csv byte-identical"
