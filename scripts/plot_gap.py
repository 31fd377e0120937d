#!/usr/bin/python3
"""gap.png and gap.svg for `epinet gap` from the CSVs it wrote (gap.csv, gap_trajectories.csv,
openloop.csv; gap.json for the fall angle when present).

Usage: /usr/bin/python3 scripts/plot_gap.py DIR
Exit status 3 (with a one-line message) if matplotlib is missing; 1 with a one-line message
naming the file for a missing, empty or malformed CSV; the CSVs are untouched.

A start that is lost (fell, diverged or did not settle) is never drawn as a balanced one: it is
a grey × in the basin chart, and its θ(t) is dashed and ends in a red ×; a basin that reaches
the end of the θ0 grid is written "≥ x".
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from report_lib import FAIL_COLOR, basin, fmt_censored, read_csv, run_one_line, save_figure, style  # noqa: E402

GAP = "theta0_deg:f,controller,plant,success:b,max_abs_theta_deg:f,cost:f"
TRAJ = "theta0_deg:f,controller,plant,step:i,t:f,theta_deg:f"
OPENLOOP = "theta0_deg:f,mujoco_deg:f,linearised_deg:f,euler_deg:f"


def fall_angle(d):
    path = os.path.join(d, "gap.json")
    try:
        with open(path, encoding="utf-8") as f:
            return float(json.load(f).get("fall_angle_deg", 90.0))
    except (OSError, ValueError, TypeError, AttributeError):
        return 90.0


def plot(plt, d):
    rows = read_csv(os.path.join(d, "gap.csv"), GAP)
    traj = read_csv(os.path.join(d, "gap_trajectories.csv"), TRAJ)
    openloop = read_csv(os.path.join(d, "openloop.csv"), OPENLOOP, required=False)
    fall = fall_angle(d)
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    colors = {c: plt.cm.tab10(i % 10) for i, c in enumerate(controllers)}
    cart = any(r["theta0_deg"] > 0 for r in rows)
    grid_end = max(r["theta0_deg"] for r in rows)

    fig = plt.figure(figsize=(17, 11))
    gs = fig.add_gridspec(2, 3, height_ratios=[1.0, 1.0])

    # (a) balanced vs theta0: one row per controller, linear above MuJoCo, with the basin.
    ax = fig.add_subplot(gs[0, :2])
    labels = []
    for i, c in enumerate(controllers):
        for j, plant in enumerate(["linear", "mujoco"]):
            y = 2 * (len(controllers) - 1 - i) + (1 - j)
            pts = sorted((r["theta0_deg"], bool(r["success"])) for r in rows if r["controller"] == c and r["plant"] == plant)
            if not pts:
                continue
            ok = [t for t, s in pts if s]
            bad = [t for t, s in pts if not s]
            ax.plot(ok, [y] * len(ok), "s", ms=5, color=colors[c], ls="none")
            ax.plot(bad, [y] * len(bad), "x", ms=6, color=FAIL_COLOR, ls="none")
            b, censored = basin(pts)
            txt = "none" if b is None else fmt_censored(b, grid_end if censored else None, "g", "°")
            if cart:
                ax.annotate(f"basin {txt}", (grid_end, y), xytext=(12, 0), textcoords="offset points", va="center",
                            fontsize=10, annotation_clip=False)
            labels.append((y, "%s / %s" % (c, plant)))
    ax.set_yticks([y for y, _ in labels])
    ax.set_yticklabels([lab for _, lab in labels], fontsize=10)
    ax.set_xlabel("initial angle θ0 (deg)" if cart else "start")
    ax.set_xlim(-0.02 * max(grid_end, 1), grid_end * 1.18 + 1)
    ax.set_title("Balanced from θ0?  ■ balanced, × lost (fell, diverged or not settled); "
                 "basin ≥ x: every start of the grid balanced")
    ax.grid(axis="y", alpha=0)

    # (b) open-loop divergence at zero force.
    ax = fig.add_subplot(gs[0, 2])
    if openloop:
        th0 = [r["theta0_deg"] for r in openloop]
        x = list(range(len(th0)))
        ax.bar([i - 0.27 for i in x], [r["mujoco_deg"] for r in openloop], 0.27, label="MuJoCo", color="k")
        ax.bar(x, [r["linearised_deg"] for r in openloop], 0.27, label="exact linearisation (ZOH)", color="tab:blue")
        ax.bar([i + 0.27 for i in x], [r["euler_deg"] for r in openloop], 0.27, label="paper's Euler model",
               color="tab:orange")
        ax.set_xticks(x)
        ax.set_xticklabels(["%g" % t for t in th0])
        ax.set_xlabel("θ0 (deg)")
        ax.set_ylabel("θ after 0.5 s at zero force (deg)")
        ax.set_title("Open loop: nonlinear vs linear predictions")
        ax.legend(fontsize=10)
    else:
        ax.axis("off")
        ax.text(0.5, 0.5, "no openloop.csv (point mass)", ha="center", va="center", transform=ax.transAxes)

    # (c) θ trajectories on MuJoCo and on the linear model for up to three controllers.
    shown = [c for c in ["W_star_mujoco", "W_star_paper"] if c in controllers]
    learned = [c for c in controllers if c.startswith("learned_mujoco")]
    if learned:
        shown.append(learned[-1])
    success = {(r["controller"], r["plant"], r["theta0_deg"]): bool(r["success"]) for r in rows}
    for k, c in enumerate(shown[:3]):
        ax = fig.add_subplot(gs[1, k])
        starts = sorted({r["theta0_deg"] for r in traj if r["controller"] == c})
        cmap = plt.cm.viridis
        lost = 0
        for i, t0 in enumerate(starts):
            col = cmap(i / max(1, len(starts) - 1))
            for plant, ls in [("mujoco", "-"), ("linear", ":")]:
                pts = sorted((r["t"], r["theta_deg"]) for r in traj
                             if r["controller"] == c and r["plant"] == plant and r["theta0_deg"] == t0)
                if not pts:
                    continue
                ok = success.get((c, plant, t0), True)
                lim = 1.12 * fall
                xs = [p[0] for p in pts]
                ys = [max(-lim, min(lim, p[1])) for p in pts]
                ax.plot(xs, ys, "--" if not ok else ls, color=col, lw=1.5,
                        label=("θ0 = %g°%s" % (t0, "" if ok else ", lost")) if plant == "mujoco" else None)
                if not ok:
                    lost += 1
                    ax.plot([xs[-1]], [ys[-1]], "X", ms=10, color="firebrick")
        ax.set_xlim(0, 6)
        ax.set_ylim(-1.15 * fall, 1.15 * fall)
        for s in (1, -1):
            ax.axhline(s * fall, color="firebrick", ls=":", lw=1)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("θ (deg)")
        ax.set_title("%s: MuJoCo solid, linear dotted\n%d lost runs: dashed, × where they end" % (c, lost))
        ax.legend(fontsize=10, loc="lower right")

    fig.suptitle("Cart-pole: where the linear theory stops holding (network controller u = W Ω); "
                 "red dotted: the fall angle, curves beyond it are cut at the frame")
    save_figure(plt, fig, d, "gap")


def plot_mjcf(plt, d):
    """`epinet gap --plant mjcf`: W* of the model's linearisation from a grid of perturbations of
    one joint, run on MuJoCo and on the linearisation (docs/method.md §9)."""
    with open(os.path.join(d, "gap.json"), encoding="utf-8") as f:
        info = json.load(f)
    unit = info.get("unit", "deg")
    col = "delta_" + unit
    rows = read_csv(os.path.join(d, "gap.csv"), f"{col}:f,plant,returned:b,final_rel:f,max_abs_dev_{unit}:f,limit_steps:i")
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    colors = {"mujoco": "tab:blue", "linearised": "tab:orange"}
    for plant in ("mujoco", "linearised"):
        pts = [r for r in rows if r["plant"] == plant]
        ok = [r for r in pts if r["returned"]]
        lost = [r for r in pts if not r["returned"]]
        b = info.get("basin", {}).get(plant)
        label = "%s (returns up to %s %s)" % (plant, "%g" % b if b is not None else "?", unit)
        y = 1.0 if plant == "mujoco" else 0.0
        axes[0].plot([r[col] for r in ok], [y] * len(ok), "o", color=colors[plant], ms=4, label=label)
        axes[0].plot([r[col] for r in lost], [y] * len(lost), "x", color=FAIL_COLOR, ms=6)
        fin = [r for r in pts if math.isfinite(r["max_abs_dev_" + unit])]  # a diverged run has inf
        axes[1].semilogy([r[col] for r in fin], [max(abs(r["max_abs_dev_" + unit]), 1e-300) for r in fin], "o-",
                         ms=3, color=colors[plant], label=plant)
        fin_lost = [r for r in lost if math.isfinite(r["max_abs_dev_" + unit])]
        axes[1].plot([r[col] for r in fin_lost], [max(abs(r["max_abs_dev_" + unit]), 1e-300) for r in fin_lost], "x",
                     color=FAIL_COLOR, ms=6)
    axes[0].set_yticks([0, 1], ["linearised", "MuJoCo"])
    axes[0].set_ylim(-0.6, 1.6)
    axes[0].set_xlabel("initial perturbation of %s (%s)" % (info.get("joint", "?"), unit))
    axes[0].set_title("returned to the operating point (dots) or lost (×)")
    axes[0].legend(fontsize=9, loc="upper right")
    axes[1].set_xlabel("initial perturbation of %s (%s)" % (info.get("joint", "?"), unit))
    axes[1].set_ylabel("max |deviation| of a mapped joint (%s)" % unit)
    axes[1].set_title("largest deviation over the run (× lost)")
    axes[1].legend(fontsize=9)
    rules = info.get("stop_rules")
    title = "%s: W* of MuJoCo's linearisation on MuJoCo and on the linearisation" % os.path.basename(
        str(info.get("model", "model")))
    if rules:  # which rule ends a run early on each side (gap.csv's stopped_by)
        title += "\nstopped by: MuJoCo %s; linearised %s" % (rules.get("mujoco", "?"), rules.get("linearised", "?"))
    fig.suptitle(title, **({"fontsize": 10} if rules else {}))
    save_figure(plt, fig, d, "gap")


def main(d):
    plt = style()
    if plt is None:
        print("plot_gap.py: matplotlib is not installed for %s (Debian: apt-get install python3-matplotlib); "
              "gap.csv/gap.json were written, gap.png was not" % sys.executable, file=sys.stderr)
        return 3
    if os.path.exists(os.path.join(d, "gap_trajectories.csv")):
        return run_one_line("plot_gap.py", d, lambda: plot(plt, d))
    return run_one_line("plot_gap.py", d, lambda: plot_mjcf(plt, d))

if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: plot_gap.py DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
