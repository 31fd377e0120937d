#!/usr/bin/python3
"""gap.png for `epinet gap` from the CSVs it wrote (gap.csv, gap_trajectories.csv, openloop.csv).

Usage: /usr/bin/python3 scripts/plot_gap.py DIR
Exit status 3 (with a one-line message) if matplotlib is missing; the CSVs are untouched.
"""
import csv
import os
import sys


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main(d):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_gap.py: matplotlib is not installed for %s (Debian: apt-get install python3-matplotlib); "
              "gap.csv/gap.json were written, gap.png was not" % sys.executable, file=sys.stderr)
        return 3
    rows = read(os.path.join(d, "gap.csv"))
    traj = read(os.path.join(d, "gap_trajectories.csv"))
    ol_path = os.path.join(d, "openloop.csv")
    openloop = read(ol_path) if os.path.exists(ol_path) else []
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    colors = {c: plt.cm.tab10(i % 10) for i, c in enumerate(controllers)}

    fig = plt.figure(figsize=(15, 9.5))
    gs = fig.add_gridspec(2, 3, height_ratios=[1.0, 1.0], hspace=0.35, wspace=0.28)

    # (a) balanced vs theta0: one row per controller, linear above MuJoCo.
    ax = fig.add_subplot(gs[0, :2])
    labels = []
    for i, c in enumerate(controllers):
        for j, plant in enumerate(["linear", "mujoco"]):
            y = 2 * (len(controllers) - 1 - i) + (1 - j)
            pts = [r for r in rows if r["controller"] == c and r["plant"] == plant]
            th = [float(r["theta0_deg"]) for r in pts]
            ok = [r["success"] == "1" for r in pts]
            ax.scatter([t for t, s in zip(th, ok) if s], [y] * sum(ok), s=14, marker="s", color=colors[c])
            ax.scatter([t for t, s in zip(th, ok) if not s], [y] * (len(ok) - sum(ok)), s=14, marker="x",
                       color="0.6")
            labels.append((y, "%s / %s" % (c, plant)))
    ax.set_yticks([y for y, _ in labels])
    ax.set_yticklabels([l for _, l in labels], fontsize=8)
    ax.set_xlabel("initial angle theta0 (deg)")
    ax.set_title("Balanced from theta0?  (square = balanced, x = lost: fell, diverged or not settled)")
    ax.grid(axis="x", alpha=0.3)

    # (b) open-loop divergence at zero force.
    ax = fig.add_subplot(gs[0, 2])
    if openloop:
        th0 = [float(r["theta0_deg"]) for r in openloop]
        w = 1.0
        x = list(range(len(th0)))
        ax.bar([i - 0.27 for i in x], [float(r["mujoco_deg"]) for r in openloop], 0.27, label="MuJoCo", color="k")
        ax.bar(x, [float(r["linearised_deg"]) for r in openloop], 0.27, label="exact linearisation (ZOH)",
               color="tab:blue")
        ax.bar([i + 0.27 for i in x], [float(r["euler_deg"]) for r in openloop], 0.27, label="paper's Euler model",
               color="tab:orange")
        ax.set_xticks(x)
        ax.set_xticklabels(["%g" % t for t in th0])
        ax.set_xlabel("theta0 (deg)")
        ax.set_ylabel("theta after 0.5 s, zero force (deg)")
        ax.set_title("Open loop: nonlinear vs linear predictions")
        ax.legend(fontsize=8)
        ax.grid(axis="y", alpha=0.3)

    # (c) theta trajectories on MuJoCo and on the linear model for two controllers.
    shown = [c for c in ["W_star_mujoco", "W_star_paper"] if c in controllers]
    learned = [c for c in controllers if c.startswith("learned_mujoco")]
    if learned:
        shown.append(learned[-1])
    for k, c in enumerate(shown[:3]):
        ax = fig.add_subplot(gs[1, k])
        starts = sorted({float(r["theta0_deg"]) for r in traj if r["controller"] == c})
        cmap = plt.cm.viridis
        for i, t0 in enumerate(starts):
            col = cmap(i / max(1, len(starts) - 1))
            for plant, ls in [("mujoco", "-"), ("linear", ":")]:
                pts = [r for r in traj if r["controller"] == c and r["plant"] == plant and float(r["theta0_deg"]) == t0]
                if not pts:
                    continue
                t = [float(r["t"]) for r in pts]
                y = [float(r["theta_deg"]) for r in pts]
                ax.plot(t, y, ls, color=col, lw=1.4, label=("theta0 = %g" % t0) if plant == "mujoco" else None)
        ax.set_xlim(0, 6)
        ax.set_ylim(-100, 100)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("theta (deg)")
        ax.set_title("%s: MuJoCo (solid) vs linear (dotted)" % c, fontsize=10)
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(alpha=0.3)

    fig.suptitle("Cart-pole: where the linear theory stops holding (network controller u = W Omega)", fontsize=13)
    out = os.path.join(d, "gap.png")
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: plot_gap.py DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
