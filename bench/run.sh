#!/usr/bin/env bash
# bench/run.sh [BUILD_DIR] — learner benchmarks side by side with the NumPy peer.
# Prints per-iteration times at n = 10, 20 (and 40 for the C++ side), the ratio against
# numpy.linalg.lstsq on the same regression, the accuracy (H_eval_err) of both, and the
# paper-settings learn times. Needs a Release build (cmake --workflow --preset release).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build/release}
bin=$build/bench_learner
[ -x "$bin" ] || { echo "bench/run.sh: $bin not found; build first: cmake --workflow --preset release" >&2; exit 2; }
py=/usr/bin/python3
$py -c 'import numpy' 2>/dev/null || { echo "bench/run.sh: Debian's python3-numpy is missing (./setup.sh installs it)" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" --benchmark_format=json --benchmark_out="$tmp/cpp.json" --benchmark_out_format=json \
  --benchmark_filter='BM_PolicyIteration/(10|20)/0|BM_PolicyIteration/40|BM_Learn' > /dev/null
"$py" "$here/peer.py" 10 20 > "$tmp/peer.jsonl"
blas=$(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3 2>/dev/null || echo unknown)
"$py" - "$tmp/cpp.json" "$tmp/peer.jsonl" "$blas" <<'PY'
import json, sys
cpp = json.load(open(sys.argv[1]))["benchmarks"]
peer = {d["n"]: d for d in map(json.loads, open(sys.argv[2]))}
print(f"NumPy peer BLAS: {sys.argv[3]}")
print(f"{'case':<34}{'epinet ms':>11}{'numpy ms':>11}{'ratio':>8}{'H_err epinet':>14}{'H_err numpy':>13}")
for b in cpp:
    name = b["name"]
    ms = b["real_time"] if b["time_unit"] == "ms" else b["real_time"] / 1e6
    if name.startswith("BM_PolicyIteration"):
        n = int(name.split("/")[1])
        label = f"policy iteration n={n} T={int(b['T'])}"
        if n in peer:
            p = peer[n]
            print(f"{label:<34}{ms:>11.2f}{p['seconds']*1e3:>11.1f}{p['seconds']*1e3/ms:>7.1f}x"
                  f"{b['H_eval_err']:>14.2e}{p['H_eval_err']:>13.2e}")
        else:
            print(f"{label:<34}{ms:>11.2f}{'-':>11}{'-':>8}{b['H_eval_err']:>14.2e}{'-':>13}")
    elif name.startswith("BM_Learn"):
        print(f"{'learn ' + b['label'] + ' (paper settings)':<34}{ms:>11.2f}{'':>11}{'':>8}"
              f"{'W_rel_err ' + format(b['W_rel_err'], '.1e'):>27}")
PY
