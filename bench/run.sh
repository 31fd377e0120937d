#!/usr/bin/env bash
# bench/run.sh [BUILD_DIR] — the learner's per-iteration benchmark side by side with the
# NumPy/SciPy peer (bench/peer.py), in one run. Prints, at n = 10, 20, 30, 40 (point mass,
# T = 500 at n = 10, else 2p):
#   * epinet's whole policy iteration with `auto` (mixed precision from p = 512 on), `csne` (the
#     double Gram matrix) and `qr` (bench_learner), the phases of the solve, its first
#     iteration against the later ones, the solve alone and its GFLOP/s against the machine's
#     measured DGEMM rate (the better of Eigen on 2 threads and numpy.matmul on OpenBLAS);
#   * SciPy's solve alone, qr_multiply + solve_triangular and lstsq(gelsy), on Debian's OpenBLAS,
#     and the ratios of their times to epinet's whole iteration;
#   * the accuracy H_eval_err of every method against the known H_W;
#   * the paper-settings learn times.
# The peer runs with OPENBLAS_CORETYPE unset for its command alone (OpenBLAS then picks its
# kernel for the CPU); tests and the C++ side never depend on it. Both run under `nice`, as the
# machine may be shared: compare minima, and see the load printed first.
# Needs a Release build (cmake --workflow --preset release) and Debian's python3-numpy,
# python3-scipy and libopenblas0-pthread (./setup.sh installs them).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build/release}
bin=$build/bench_learner
[ -x "$bin" ] || { echo "bench/run.sh: $bin not found; build first: cmake --workflow --preset release" >&2; exit 2; }
py=/usr/bin/python3
$py -c 'import numpy, scipy' 2>/dev/null ||
  { echo "bench/run.sh: Debian's python3-numpy / python3-scipy is missing (./setup.sh installs them)" >&2; exit 2; }
sizes=${EPINET_BENCH_SIZES:-"10 20 30 40"}

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
filter="BM_PolicyIteration/($(echo $sizes | tr ' ' '|'))/[013]/|BM_Dgemm|BM_Learn"
nice -n 5 "$bin" --benchmark_format=json --benchmark_out="$tmp/cpp.json" --benchmark_out_format=json \
  --benchmark_filter="$filter" > /dev/null
env -u OPENBLAS_CORETYPE nice -n 5 "$py" "$here/peer.py" $sizes > "$tmp/peer.jsonl"
echo "load after:  $(cut -d' ' -f1-3 /proc/loadavg)"
# EPINET_BENCH_KEEP=DIR keeps the raw results (cpp.json, peer.jsonl).
if [ -n "${EPINET_BENCH_KEEP:-}" ]; then mkdir -p "$EPINET_BENCH_KEEP" && cp "$tmp/cpp.json" "$tmp/peer.jsonl" "$EPINET_BENCH_KEEP/"; fi
"$py" - "$tmp/cpp.json" "$tmp/peer.jsonl" <<'PY'
import json, sys
cpp = json.load(open(sys.argv[1]))["benchmarks"]
lines = [json.loads(l) for l in open(sys.argv[2])]
info, peer = lines[0], {(d["n"], d["method"]): d for d in lines[1:]}
# The fastest whole iteration (the peer reports minima too); the mean where a build lacks it.
ms = lambda b: b.get("iteration_ms") or (b["real_time"] if b["time_unit"] == "ms" else b["real_time"] / 1e6)
pi = {}
for b in cpp:
    if b["name"].startswith("BM_PolicyIteration"):
        n = int(b["name"].split("/")[1])
        pi[(n, b["label"])] = b
eigen = {int(b["name"].split("/")[1]): b["GFLOPs"] / 1e9 for b in cpp if b["name"].startswith("BM_Dgemm")}
dgemm = max([info["dgemm_gflops"]] + list(eigen.values()))
print(f"peer: {info['peer']}, BLAS {info['blas']}, OPENBLAS_CORETYPE {info['OPENBLAS_CORETYPE']}")
print("DGEMM 2000x2000 GFLOP/s: Eigen " + ", ".join(f"{t} thread(s) {g:.1f}" for t, g in sorted(eigen.items())) +
      f"; numpy.matmul (OpenBLAS) {info['dgemm_gflops']:.1f}; machine rate used below: {dgemm:.1f}")
print()
print("one policy iteration, point mass (ms, minima; ratios = peer solve time / epinet auto whole iteration)")
hdr = (f"{'n':>3}{'T':>6}{'p':>6} | {'auto':>8}{'used':>6}{'first/x':>8}{'solve':>8}{'GF/s':>7}{'%DGEMM':>7}"
       f"{'csne':>9}{'qr':>9} |{'qr_mult':>9}{'gelsy':>9}{'x qr_m':>7}{'x gelsy':>8} |"
       f" {'H_err auto':>10}{'csne':>9}{'qr':>9}{'qr_mult':>9}{'gelsy':>9}")
print(hdr)
used_name = lambda b: "mixed" if b["used_mixed"] else ("csne" if b["used_csne"] else "qr")
phases = []
for n in sorted({k[0] for k in pi}):
    a, c, q = pi.get((n, "auto")), pi.get((n, "csne")), pi.get((n, "qr"))
    if a is None:
        continue
    qm, gy = peer.get((n, "qr_multiply")), peer.get((n, "gelsy"))
    t = ms(a)
    f = lambda d: f"{d['seconds'] * 1e3:>9.1f}" if d else f"{'-':>9}"
    r = lambda d, w: f"{d['seconds'] * 1e3 / t:>{w}.2f}" if d else f"{'-':>{w}}"
    e = lambda d, k="H_eval_err": f"{d[k]:>9.1e}" if d else f"{'-':>9}"
    print(f"{n:>3}{int(a['T']):>6}{int(a['p']):>6} | {t:>8.1f}{used_name(a):>6}{a['first_ms'] / t:>7.2f}{'c' if a.get('first_csne') else ' '}{a['solve_ms']:>8.1f}"
          f"{a['GFLOPs']:>7.1f}{100 * a['GFLOPs'] / dgemm:>6.0f}%{ms(c) if c else float('nan'):>9.1f}"
          f"{ms(q) if q else float('nan'):>9.1f} |"
          f"{f(qm)}{f(gy)}{r(qm, 7)}{r(gy, 8)} | {a['H_eval_err']:>10.1e}{e(c)}{e(q)}{e(qm)}{e(gy)}")
    for b in (a, c):
        if b is not None:
            phases.append(f"n={n} {b['label']} ({used_name(b)}): episode {b['episode_ms']:.1f}, Gram {b['gram_ms']:.1f}, "
                          f"Cholesky {b['factor_ms']:.1f}, refinement {b['refine_ms']:.1f} ms "
                          f"({int(b['corrections'])} corrections), cond {b['cond']:.0f}")
print("first/x: a fresh workspace's first iteration over the fastest later one (c: it ran csne, where auto starts)")
warm = [f"n={n} {s} {pi[(n, s)]['first_ms'] / ms(pi[(n, s)]):.2f}" for n, s in sorted(pi)
        if s in ("csne", "qr") and "first_ms" in pi[(n, s)]]
if warm:
    print("warm-up alone (first/x of one solver throughout): " + ", ".join(warm))
print("phases (minima, ms; Gram includes the equilibration and, for mixed, the conversion to float):")
for line in phases:
    print("  " + line)
for n in sorted({k[0] for k in peer if k[1] == "numpy_lstsq"}):
    d = peer[(n, "numpy_lstsq")]
    print(f"numpy.linalg.lstsq whole iteration n = {n}: {d['seconds'] * 1e3:.1f} ms, H_eval_err {d['H_eval_err']:.1e}")
other = sorted(k for k in pi if k[1] not in ("auto", "qr", "csne"))
if other:
    print("other solvers (whole iteration ms, H_eval_err): " +
          "; ".join(f"n={n} {s} {ms(pi[(n, s)]):.1f} {pi[(n, s)]['H_eval_err']:.0e}" for n, s in other))
for b in cpp:
    if b["name"].startswith("BM_LearnIterations"):
        n = int(b["name"].split("/")[1])
        print(f"learn at n = {n} (W0 = 0, T = 2p), the learner's own times: first iteration {b['first_ms']:.1f} ms, "
              f"median later {b['later_median_ms']:.1f} ms (first/later {b['first_ms'] / b['later_median_ms']:.2f}); "
              f"{int(b['episodes'])} episodes in {b['learn_ms']:.0f} ms, {int(b['used_mixed'])} mixed, "
              f"{int(b['used_csne'])} csne")
for b in cpp:
    if b["name"].startswith("BM_Learn/"):
        print(f"whole learn, {b['label']}, paper settings: {ms(b):.1f} ms, {int(b['episodes'])} episodes, "
              f"W_rel_err {b['W_rel_err']:.1e}")
PY
