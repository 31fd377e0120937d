#!/usr/bin/env python3
"""Overhead of epinet.learn over the C++ learner on the paper-settings runs.

    /usr/bin/python3 bench/python_overhead.py [BUILD_DIR] [--reps N] [--rounds K]

C++: bench_learner's BM_Learn (RunLearn(Resolve(Config{})), the point mass and the cart-pole with
every key at the paper's default, seed 1). Python: epinet.learn(plant=...) with the same settings,
timed around the call (dict conversion, Resolve, MakeBackend, RunLearn with the GIL released, the
result object). Both are run in K alternating rounds of N repetitions on the same machine; the
per-call minimum and median over all rounds are compared. Also printed: the Python-side time not
spent inside RunLearn (perf_counter around the call minus the report's own wall_s), alone and
relative to that call's RunLearn time ("paired": robust on a loaded machine, where the two
processes' timings drift by more than the overhead).
Then the environment: per-step time of epinet.Env.step (reward, termination check, info dict)
against Plant.step (the bare C++ step behind one binding call) on the MuJoCo cart-pole.
Needs a Release build with EPINET_PYTHON (cmake --workflow --preset release).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("build", nargs="?", default=os.path.join(here, "..", "build", "release"))
ap.add_argument("--reps", type=int, default=20)
ap.add_argument("--rounds", type=int, default=3)
args = ap.parse_args()
build = os.path.abspath(args.build)
sys.path.insert(0, os.path.join(build, "python"))
import epinet  # noqa: E402

bench = os.path.join(build, "bench_learner")
plants = {"pointmass": 0, "cartpole": 1}
cpp = {p: [] for p in plants}
py = {p: [] for p in plants}
inside = {p: [] for p in plants}

for p in plants:  # warm-up (page cache, allocator)
    epinet.learn(plant=p)
for _ in range(args.rounds):
    out = subprocess.run([bench, "--benchmark_filter=BM_Learn/", f"--benchmark_repetitions={args.reps}",
                          "--benchmark_min_time=0", "--benchmark_format=json"],
                         capture_output=True, text=True, check=True).stdout
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "iteration":
            plant = b["label"]
            ms = b["real_time"] if b["time_unit"] == "ms" else b["real_time"] / 1e6
            cpp[plant].append(ms * 1e-3)
    for p in plants:
        for _ in range(args.reps):
            t0 = time.perf_counter()
            r = epinet.learn(plant=p)
            dt = time.perf_counter() - t0
            py[p].append(dt)
            inside[p].append((dt - r.wall_s, r.wall_s))

print(f"epinet {epinet.__version__}, {args.rounds} rounds x {args.reps} runs per side")
print(f"{'paper-settings run':<20}{'C++ min ms':>11}{'py min ms':>10}{'overhead':>10}"
      f"{'C++ med ms':>11}{'py med ms':>10}{'overhead':>10}{'outside RunLearn ms':>21}{'paired':>9}")
for p in plants:
    cmin, pmin = min(cpp[p]), min(py[p])
    cmed, pmed = statistics.median(cpp[p]), statistics.median(py[p])
    outside = statistics.median(o for o, _ in inside[p])
    paired = statistics.median(o / w for o, w in inside[p])
    print(f"{p:<20}{cmin*1e3:>11.3f}{pmin*1e3:>10.3f}{(pmin/cmin-1)*100:>9.2f}%"
          f"{cmed*1e3:>11.3f}{pmed*1e3:>10.3f}{(pmed/cmed-1)*100:>9.2f}%{outside*1e3:>21.3f}{paired*100:>8.2f}%")
print("overhead: py / C++ - 1 (min and median over all runs); outside RunLearn: perf_counter around\n"
      "epinet.learn minus the report's wall_s (conversion, Resolve, MakeBackend, result object), median;\n"
      "paired: that time over the same call's wall_s, median")

# Env.step against Plant.step: the same MuJoCo cart-pole, the same inputs, K rounds of N steps.
import numpy as np  # noqa: E402

steps = 400
env = epinet.make_env(plant="cartpole", backend="mujoco", seed=1, render_mode=None)
plant = epinet.make_plant(plant="cartpole", backend="mujoco", seed=1)
W0 = epinet.learn(plant="cartpole", backend="mujoco", seed=1, theta0_max=2).W  # keeps the pole up
env_t, plant_t = [], []
for _ in range(args.rounds * 3):
    obs, _ = env.reset(options={"theta0": 2})
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(W0 @ obs)
    env_t.append((time.perf_counter() - t0) / steps)
    omega = plant.reset(plant.task_initial_state(2.0))
    t0 = time.perf_counter()
    for _ in range(steps):
        omega = plant.step(W0 @ omega)
    plant_t.append((time.perf_counter() - t0) / steps)
e, p_ = min(env_t), min(plant_t)
print(f"Env.step {e*1e6:.1f} us per step, Plant.step {p_*1e6:.1f} us (min over {len(env_t)} rounds of {steps}):"
      f" Env adds {(e/p_-1)*100:.1f} % to a MuJoCo control step")
