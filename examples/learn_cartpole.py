#!/usr/bin/env python3
"""Learn the cart-pole with epinet from Python, plot the convergence and save a few frames.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/learn_cartpole.py --out runs/example

Writes OUT/convergence.png (‖W_k+1 − W*‖/‖W*‖ and ‖ΔH‖/‖H‖ per episode), OUT/frame_*.png (the
learned policy balancing the MuJoCo cart-pole from 5°) and OUT/run/ (the files of `epinet learn`).
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import epinet  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/example-cartpole")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--frames", type=int, default=4, help="rendered frames to save")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    # The paper's cart-pole (Euler model), n = 10 units; any key of a JSON config works here.
    r = epinet.learn(plant="cartpole", backend="linear", config={"n": 10}, seed=args.seed)
    print(f"epinet {epinet.__version__}: {r.status} after {r.iterations_run} episodes, "
          f"|W - W*|/|W*| = {r.W_rel_err:.2e}, task {'success' if r.task_success else 'FAILED'}")
    r.save(os.path.join(args.out, "run"))

    it = r.iterations
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.semilogy(it["k"] + 1, it["W_rel_err"], "o-", label=r"$\|W_{k+1}-W^*\|_F/\|W^*\|_F$")
    ax.semilogy(it["k"][1:], it["dH_rel"][1:], "s--", label=r"$\|H_k-H_{k-1}\|_F/\|H_k\|_F$")
    ax.set_xlabel("episode")
    ax.set_title(f"cart-pole, n = {r.problem['n']}, seed {args.seed}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "convergence.png"), dpi=120)

    # The learned policy on the MuJoCo cart-pole, rendered headless; keep a few frames.
    frames = epinet.render_frames(policy=r, width=320, height=240, seconds=2.0)
    picks = np.linspace(0, len(frames) - 1, args.frames).round().astype(int)
    for i in picks:
        plt.imsave(os.path.join(args.out, f"frame_{i:03d}.png"), frames[i])
    print(f"wrote {args.out}/convergence.png and {len(picks)} of {len(frames)} frames")


if __name__ == "__main__":
    main()
