#!/usr/bin/python3
"""A small synthetic `epinet reproduce` directory for the report tests: every table the program
writes (schema.json, the schemas of studies/table_schema.cc), a few rows each, with failed runs
of every status (fell, diverged, max_iter, rank_deficient) and a basin that reaches the end of
its grid, so the report's honesty logic is exercised. Deterministic; a few hundred kB at most.

The regions of attraction (roa*, a 5x5 slice of two controllers, one with a certificate that
holds a point that did not return) and a curriculum of three stages (the last one fell) are
written too, unless --no-roa: reproduce directories made before those experiments lack them.

Usage: make_fixture.py DIR [--noise] [--no-version] [--no-roa]
  --noise       also write the one-problem exploration tables (exploration_noise*.csv)
  --no-version  leave version/git_commit out of manifest.json
  --no-roa      leave the roa* and curriculum tables out
"""
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
# The schema of every table the program writes, as its manifests record it ("schema"; ctest
# test_table_schema checks this file against studies/table_schema.cc), and two tables of the
# report's own that no command writes yet: one problem learned under several noise seeds.
with open(os.path.join(HERE, "schema.json"), encoding="utf-8") as _f:
    SCHEMA = json.load(_f)
SCHEMA.update({
    "exploration_noise": "run:int,plant:text,backend:text,sigma2:real,problem_seed:int,noise_seed:int,status:text,"
                         "W_rel_err:real,iterations:int,task_success:flag",
    "exploration_noise_w": "run:int,plant:text,backend:text,sigma2:real,problem_seed:int,noise_seed:int,element:text,"
                           "value:real,optimum:real",
})
# CSV headers without the leading run id.
HEADERS = {k: ",".join(c.partition(":")[0] for c in v.split(",")[1:]) for k, v in SCHEMA.items()}
PLANTS = ["pointmass", "cartpole"]
BACKENDS = ["linear", "mujoco"]
NINE = ["W0_0", "W0_2", "W0_4", "W1_0", "W1_2", "W1_4", "W2_0", "W2_2", "W2_4"]
N_UNITS, N_COLS = 4, 8


def num(v):
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    return str(v)


def wstar(p, b, i, j, seed=1):
    return round((3.0 if p == "cartpole" else 1.0) * math.sin(1.3 * i + 0.7 * j + 0.1 * seed) * (8 + 4 * (b == "mujoco")), 4)


ROA_X = [-40.0, -20.0, 0.0, 20.0, 40.0]
ROA_Y = [-200.0, -100.0, 0.0, 100.0, 200.0]
ROA_CONTROLLERS = ["W_star_mujoco", "learned_mujoco_curriculum"]


def roa_outcome(c, plant, ix, iy):
    """A diamond of returns around the centre: |ix−2| + |iy−2| ≤ 3 on the linearisation, ≤ 1 for
    W* and ≤ 2 for the learned W on MuJoCo, whose corners are diverged, limit and stayed."""
    r = abs(ix - 2) + abs(iy - 2)
    if plant == "linearised":
        return "returned" if r <= 3 else "fell"
    corners = {(0, 0): "diverged", (4, 0): "limit", (4, 4): "stayed"}
    if c != "W_star_mujoco" and (ix, iy) in corners:
        return corners[(ix, iy)]
    return "returned" if r <= (1 if c == "W_star_mujoco" else 2) else "fell"


def make_roa(T):
    """roa* and curriculum. Returned shares (of 25): W* 5 (20 %) on MuJoCo, learned 13 (52 %),
    both 25 − 4 = 21 (84 %) on the linearisation; basins along x at y = 0: W* 20 on MuJoCo, the
    rest reach the grid's end (40). The learned H's certificate holds 1 point that did not return."""
    for axis, name, unit, vals in (("x", "qpos:hinge", "deg", ROA_X), ("y", "qvel:hinge", "deg/s", ROA_Y)):
        T["roa_axes"].append([axis, name, unit, vals[0], vals[-1], len(vals)])
    for c in ROA_CONTROLLERS:
        for plant in ("mujoco", "linearised"):
            n_ret = 0
            for iy, y in enumerate(ROA_Y):
                for ix, x in enumerate(ROA_X):
                    o = roa_outcome(c, plant, ix, iy)
                    n_ret += o == "returned"
                    tr = 0.5 + 0.4 * (abs(ix - 2) + abs(iy - 2)) if o == "returned" else float("nan")
                    T["roa"].append([c, plant, ix, iy, x, y, o, tr])
            basin = None
            for ix in range(2, 5):
                if roa_outcome(c, plant, ix, 2) != "returned":
                    break
                basin = ROA_X[ix]
            T["roa_summary"].append([c, plant, n_ret / 25, n_ret * 2000.0, float("nan") if basin is None else basin])
    nan = float("nan")
    P = (0.02, 0.001, 0.0004)
    T["roa_certificates"] += [
        ["W_star_mujoco", "lyapunov", 1, 1.0, 0, 0.04, 0.2, 0, 120, 500, *P],
        ["W_star_mujoco", "learned_H", 0, nan, 0, nan, nan, 0, 0, 0, nan, nan, nan],
        ["learned_mujoco_curriculum", "lyapunov", 1, 1.5, 0, 0.08, 0.1538, 0, 110, 500, *P],
        ["learned_mujoco_curriculum", "learned_H", 1, 2.0, 1, 0.12, 0.2308, 1, 0, 500, *P],
    ]
    # The last stage fell: its basin (30°, of the last iterate) beats W*'s 20° but is not a result.
    T["curriculum"] += [
        [1, 2.0, "converged", 4, 2000, 2.4e-3, 16.0, 0.36, 0.08, 1],
        [2, 5.0, "converged", 5, 2500, 8.1e-3, 24.0, 0.52, 0.12, 1],
        [3, 10.0, "fell", 1, 500, 6.8, 30.0, 0.6, 0.0, 0],
    ]


def make(d, noise=False, version=True, roa=True):
    os.makedirs(d, exist_ok=True)
    T = {k: [] for k in HEADERS}
    # Convergence: every run converges except the MuJoCo cart-pole's seed 1 (fell at k = 0).
    for b in BACKENDS:
        for p in PLANTS:
            for seed in (1, 2):
                if p == "cartpole" and b == "mujoco" and seed == 1:
                    T["convergence"].append([p, b, seed, 0, 6.8, float("inf"), float("nan"), 1.0, "fell"])
                    continue
                K = 6 if p == "cartpole" else 8 + seed
                for k in range(K):
                    e = 10 ** (-(k * 13.0 / (K - 1)))
                    T["convergence"].append([p, b, seed, k, e, e * 0.1, 1e-13, e, "converged"])
    for b in BACKENDS:
        for p in PLANTS:
            fell = p == "cartpole" and b == "mujoco"
            for m in ("W_star", "W_learned"):
                for i in range(N_UNITS):
                    for j in range(N_COLS):
                        v = wstar(p, b, i, j)
                        if m == "W_learned" and fell:
                            v = 300.0 * math.cos(i + 2 * j)
                        T["heatmap"].append([p, b, m, i, j, v])
            K = 1 if fell else 6
            for k in range(K):
                for e in NINE:
                    o = wstar(p, b, int(e[1]), int(e[3]))
                    T["w_elements"].append([p, b, k, e, o * (1 - 0.5 ** (k + 1)) if not fell else 40.0 * (k + 1), o])
            for t in range(20):
                for u in range(N_UNITS):
                    x = (1e4 * 1.5 ** t) if fell else 0.1 * math.exp(-0.2 * t) * math.cos(0.5 * t + u)
                    T["activity"].append([p, b, t, u, x])
            for c in ("learned", "optimal"):
                for t in range(41):
                    tm = 0.1 * t
                    if p == "pointmass":
                        q1, q2 = 1 - math.exp(-0.3 * t), 0.2 * math.sin(0.2 * t) * math.exp(-0.1 * t)
                    else:
                        q1, q2 = 0.05 * math.sin(0.4 * t), 5.0 * math.exp(-0.3 * t) * math.cos(0.6 * t)
                        if fell and c == "learned":
                            q1, q2 = 40.0 * t * t, 5.0 + 3.0 * t
                    T["trajectories"].append([p, b, c, t, tm, q1, q2])
    # Episode length: T < p rank-deficient; at T >= p converged, except one max_iter and the
    # MuJoCo cart-pole, which falls.
    for b in BACKENDS:
        for p in PLANTS:
            for ratio in (0.5, 0.99, 1.0, 2.0):
                for seed in (1, 2):
                    pp = 105
                    TT = round(ratio * pp)
                    if ratio < 1:
                        st, err = "rank_deficient", float("nan")
                    elif p == "cartpole" and b == "mujoco":
                        st, err = "fell", 5.0
                    elif p == "pointmass" and b == "linear" and ratio == 2.0 and seed == 2:
                        st, err = "max_iter", 0.3
                    else:
                        st, err = "converged", 1e-13 * (1 + seed)
                    T["episode_length"].append([p, b, 10, pp, TT, TT / pp, seed, st, err, 7])
    for p in PLANTS:
        for n in (2, 4, 6):
            pp = (4 + 2 * n) * (5 + 2 * n) // 2
            for off in (-1, 0):
                T["threshold"].append([p, n, pp, pp + off, off, "converged" if off == 0 else "rank_deficient",
                                       1e-13 if off == 0 else float("nan")])
    # Discount: W*_γ fails the task for γ = 0.3 on the cart-pole.
    for b in BACKENDS:
        for p in PLANTS:
            for g in (0.3, 0.8, 0.99):
                fails = p == "cartpole" and g == 0.3
                T["discount"].append([p, b, g, 0 if fails else 1, 30.0 if fails else 1e-4, 1.2 if fails else 0.8,
                                      "converged", 1e-12, 1])
                for t in range(30):
                    c = (1.0 * 1.2 ** t) if fails else 1.0 * math.exp(-g * 0.3 * t)
                    T["discount_cost"].append([p, b, g, t, c])
    # Exploration: one diverged run at σ² = 1 (point mass, linear, seed 2).
    for b in BACKENDS:
        for p in PLANTS:
            for s2 in (1e-8, 1e-4, 1.0):
                for seed in (1, 2):
                    bad = p == "pointmass" and b == "linear" and s2 == 1.0 and seed == 2
                    st = "diverged" if bad else "converged"
                    err = 1e8 if bad else 1e-9 * (1e-8 / s2) ** 0.1
                    T["exploration"].append([p, b, s2, seed, st, err, 8, 0 if bad else 1])
                    for e in NINE:
                        o = wstar(p, b, int(e[1]), int(e[3]), seed)
                        T["exploration_w"].append([p, b, s2, seed, e, 1e5 if bad else o * (1 + err), o])
    if noise:
        for b in BACKENDS:
            for p in PLANTS:
                for s2 in (1e-8, 1e-4, 1.0):
                    for ns in (1, 2, 3):
                        bad = p == "cartpole" and b == "mujoco" and s2 == 1.0 and ns == 3
                        st = "fell" if bad else "converged"
                        err = 5.0 if bad else 1e-10 * (1 + ns) * (s2 / 1e-8) ** 0.2
                        T["exploration_noise"].append([p, b, s2, 1, ns, st, err, 8, 0 if bad else 1])
                        for e in NINE:
                            o = wstar(p, b, int(e[1]), int(e[3]))
                            T["exploration_noise_w"].append([p, b, s2, 1, ns, e, o * (1 + err * (ns - 2)), o])
    # Lesions: the cart-pole's relearned policy after the lesion at k1 falls.
    for b in BACKENDS:
        for p in PLANTS:
            for tm in ("before", "k1", "converged"):
                for k in range(6):
                    les = 1 if (tm == "before" or (tm == "k1" and k >= 5) or (tm == "converged" and k >= 4)) else 0
                    T["lesion_timing"].append([p, b, tm, k, les, 0.5 * 0.5 ** k + 0.2 * les, 0.5 ** (k + 1)])
                for cond in ("intact", "lesioned_not_relearned", "lesioned_relearned"):
                    for t in range(41):
                        tmv = 0.1 * t
                        if p == "pointmass":
                            q1, q2 = 1 - math.exp(-0.3 * t) * (1.3 if cond != "intact" else 1), 0.0
                        else:
                            q1 = 0.01 * t
                            q2 = 5.0 * math.exp(-0.3 * t)
                            if cond == "lesioned_relearned" and p == "cartpole":
                                q2 = 5.0 * 1.2 ** t
                        T["lesion_trajectories"].append([p, b, tm, cond, t, tmv, q1, q2])
    for tab in ("robustness", "recovery"):
        for b in BACKENDS:
            for p in (PLANTS if tab == "robustness" else ["cartpole"]):
                for tm in ("before", "k1", "converged"):
                    for pc in ((20, 80) if tab == "recovery" else (10, 50, 80, 90)):
                        ok = int(p == "pointmass" and pc <= 80 or tab == "recovery" or pc == 10)
                        T[tab].append([p, b, tm, pc, 1, 0, "1;3", "converged" if ok else "diverged", ok,
                                       int(not (p == "pointmass" and pc == 90)), 1e-12 if ok else 3.0])
    for b in BACKENDS:
        for p in PLANTS:
            for st in ("paper", "reuse"):
                for seed in (1, 2):
                    for k in range(6):
                        T["samples"].append([p, b, st, seed, k, (k + 1) * 100 * (1 if st == "reuse" else 5),
                                             10 ** (-2.5 * k) if not (b == "mujoco" and seed == 2) else 10 ** (-0.5 * k)])
    for b in BACKENDS:
        for seed in (1, 2):
            for k in range(5):
                T["anneal"].append([b, seed, k, 0.5 + 0.1 * k, 1000 * (k + 1), 10 ** (-2 * k),
                                    "converged" if not (b == "mujoco" and seed == 2) else "max_iter",
                                    int(not (b == "mujoco" and seed == 2))])
    # Gap: every controller balances the whole grid (0–10°) on the linear model; on MuJoCo up to 4–6°.
    ctrls = ["W_star_paper", "W_star_mujoco", "learned_linear", "learned_mujoco_2deg"]
    for ci, c in enumerate(ctrls):
        for pl in ("linear", "mujoco"):
            for th in range(0, 11):
                ok = pl == "linear" or th <= 4 + (ci % 3)
                mx = th * 1.1 if ok else (95.0 + (th % 3) * 7 if th % 2 else float("inf"))
                T["gap"].append([c, pl, float(th), int(ok), mx, 10.0 * th if ok else float("inf")])
    T["gap_training"] += [["learned_linear", "linear", 10.0, "converged", 6, 1e-13, 1e-13, 1],
                          ["learned_mujoco_2deg", "mujoco", 2.0, "converged", 4, 2.4e-3, 0.16, 1],
                          ["learned_mujoco_10deg", "mujoco", 10.0, "fell", 1, 6.8, 7.0, 0]]
    for th in (5.0, 10.0, 20.0):
        T["gap_openloop"].append([th, 8 * th, 8.2 * th, 6 * th])
    for pl in ("linear", "mujoco"):
        for th in (2.0, 6.0, 10.0):
            falls = pl == "mujoco" and th >= 6
            for k in range(41 if not falls else 14):
                v = th * math.exp(-0.25 * k) * math.cos(0.5 * k) if not falls else th * 1.3 ** k
                T["gap_trajectories"].append(["W_star_mujoco", pl, th, 0.1 * k, min(v, 97.0)])
    if roa:
        make_roa(T)
    written = []
    run = 0
    for name, rows in T.items():
        if not rows:
            continue
        with open(os.path.join(d, name + ".csv"), "w") as f:
            f.write("run," + HEADERS[name] + "\n")
            for r in rows:
                run += 1
                f.write(",".join([str(run % 97)] + [num(v) for v in r]) + "\n")
        written.append(name)
    manifest = {"quick": True, "backends": BACKENDS, "experiments": sorted(written), "shard_index": 0,
                "shard_count": 1, "runs_total": 97, "runs_in_shard": 97, "tables": written,
                "schema": {name: SCHEMA[name] for name in written}, "mujoco_warnings": 3, "wall_s": 1.5}
    if version:
        manifest["version"] = "0.0-fixture"
        manifest["git_commit"] = "0123456789abcdef0123456789abcdef01234567"
    with open(os.path.join(d, "manifest.json"), "w") as f:
        f.write(json.dumps(manifest, indent=2) + "\n")
    return written


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    make(args[0], noise="--noise" in args, version="--no-version" not in args, roa="--no-roa" not in args)
