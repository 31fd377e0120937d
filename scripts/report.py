#!/usr/bin/python3
"""Figures, report.md and report.html for an `epinet reproduce` directory, made from its CSVs
and manifest.json alone.

Usage: /usr/bin/python3 scripts/report.py DIR

Writes DIR/fig_*.png and fig_*.svg (150 dpi, byte-identical on a rerun), DIR/report.md and
DIR/report.html (one self-contained page: figures inline, no external resources, no
JavaScript). Exits 1 with a one-line message on stderr naming the problem on any error (a
missing, empty or malformed CSV or manifest), 2 on bad usage. Without matplotlib the reports
are still written, without figures, and a warning is printed.

Honesty rules every figure and claim follows:
* a run whose status is not "converged" (fell, diverged, max_iter, rank_deficient) is a
  failed run: it is never drawn like a result (grey, dashed, x markers, labelled with its
  status, or left out with the count in the title) and never enters a range of results;
  ranges say how many runs they exclude;
* a value capped by its grid (a basin that reaches the end of the θ0 grid, a threshold only
  bounded by the n or T tried) is written "≥ x" and drawn with an arrow marker.
"""
import math
import os
import statistics
import sys
from collections import defaultdict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from report_doc import Doc, code, link  # noqa: E402
import roa_lib  # noqa: E402
from report_lib import (FAIL_COLOR, ReportError, basin, fail_style, fmt_censored,  # noqa: E402
                        fmt_censored_range, fmt_failures, fmt_num, fmt_range, is_ok, panel_message,
                        plural, read_csv, read_json, save_figure, split_ok, status_grid, status_word,
                        style, summarize_runs, table_schema, STATUS_LEGEND)

PLANTS = ["pointmass", "cartpole"]
TITLE = {"pointmass": "point mass", "cartpole": "cart-pole"}
TIMINGS = ["before", "k1", "converged"]
TIMING_WORDS = {"before": "before learning", "k1": "at k1 = 5", "converged": "after convergence"}

# The task check of docs/method.md §3–§4 (RunTaskCheck), re-applied to a stored trajectory where a table has
# no task_success column: point mass within 5 % of |p_T| = 1 at the end; cart-pole |θ| ≤ 10°
# throughout and |θ_T| ≤ 0.5°.
TASK_THETA_MAX_DEG, TASK_THETA_FINAL_DEG, TASK_PM_TOL = 10.0, 0.5, 0.05
PM_TARGET = (1.0, 0.0)
FALL_ANGLE_DEG = 90.0  # the MuJoCo cart-pole's default fall_angle
GAP_GRID_NOTE = "the θ0 grid of the gap study"


# ---- input -------------------------------------------------------------------------------------

def load(d):
    mpath = os.path.join(d, "manifest.json")
    if not os.path.isdir(d):
        raise ReportError(f"{d}: not a directory")
    manifest = read_json(mpath, "not an `epinet reproduce` output directory")
    if not isinstance(manifest, dict) or not isinstance(manifest.get("tables"), list):
        raise ReportError(f"{mpath}: malformed (no list of tables)")
    for k in ("quick", "backends", "runs_total"):
        if k not in manifest:
            raise ReportError(f"{mpath}: malformed (no key {k!r})")
    tables = {}
    for name in manifest["tables"]:
        if not isinstance(name, str) or not name or "/" in name:
            raise ReportError(f"{mpath}: malformed table name {name!r}")
        tables[name] = read_csv(os.path.join(d, name + ".csv"), table_schema(manifest, mpath, name))
    return manifest, tables


def elem_label(name):
    """'W0_2' -> 'W[0,2]'."""
    if name.startswith("W") and "_" in name:
        i, _, j = name[1:].partition("_")
        return f"W[{i},{j}]"
    return name


def backends_of(rows):
    return sorted({r["backend"] for r in rows}, key=lambda b: (b != "linear", b))


def finite(v):
    return v is not None and math.isfinite(v)


def pos(v, floor=1e-16):
    """A value for a log axis: floored at `floor`; None for non-finite values."""
    return max(v, floor) if finite(v) else None


def run_status(conv, plant, backend, seed=1):
    """(status, episodes) of a convergence run; ("unknown", None) without its rows. The detail
    tables (heatmap, activity, trajectories, w_elements) are all of seed 1."""
    rows = [r for r in conv if r["plant"] == plant and r["backend"] == backend and r["seed"] == seed]
    if not rows:
        return "unknown", None
    last = max(rows, key=lambda r: r["k"])
    return last["status"], last["k"] + 1


def task_check(plant, pts, full_length=None):
    """The task check (docs/method.md §3–§4) re-applied to a trajectory [(time, q1, q2)]: (success, reason)."""
    if not pts:
        return False, "no trajectory"
    if plant == "cartpole":
        over = next((p for p in pts if not math.isfinite(p[2]) or abs(p[2]) > TASK_THETA_MAX_DEG), None)
        if over is not None:
            return False, f"|θ| > {TASK_THETA_MAX_DEG:g}° at t = {over[0]:g} s"
    if full_length is not None and len(pts) < full_length:
        return False, f"diverged at t = {pts[-1][0]:g} s"
    if plant == "cartpole":
        if abs(pts[-1][2]) > TASK_THETA_FINAL_DEG:
            return False, f"final |θ| = {abs(pts[-1][2]):.2g}° > {TASK_THETA_FINAL_DEG:g}°"
        return True, ""
    err = math.hypot(pts[-1][1] - PM_TARGET[0], pts[-1][2] - PM_TARGET[1])
    if not math.isfinite(err) or err > TASK_PM_TOL * math.hypot(*PM_TARGET):
        return False, f"final distance to the target {err:.2g} m"
    return True, ""


# ---- figure helpers ----------------------------------------------------------------------------

class Figures:
    def __init__(self, plt, d):
        self.plt, self.d, self.items = plt, d, []

    def add(self, fig, name, caption, alt):
        save_figure(self.plt, fig, self.d, name)
        self.items.append((name, caption, alt))


def fail_legend_handle(plt, label="failed run (not a result)"):
    from matplotlib.lines import Line2D
    return Line2D([], [], label=label, **fail_style())


def mark_top(ax, x, label=None, color=FAIL_COLOR, marker="^"):
    """A marker at the top edge of the axes at data-x `x`: a value off the scale (∞)."""
    import matplotlib.transforms as mtrans
    tr = mtrans.blended_transform_factory(ax.transData, ax.transAxes)
    return ax.plot([x], [0.97], marker=marker, color=color, ms=8, ls="none", transform=tr, clip_on=False,
                   label=label)


def title_counts(n_ok, n_all, statuses):
    f = fmt_failures(statuses)
    return f"{n_ok}/{n_all} converged" + (f"; {f}" if f else "")


def clipped_plot(ax, x, y, lim, **kw):
    """Plot y(x) up to where it leaves [-lim, lim]; there, a triangle on the border marks the
    exit (the rest is off the scale). Returns the exit x or None."""
    xs, ys = [], []
    exit_x = None
    for a, b in zip(x, y):
        if not math.isfinite(b) or abs(b) > lim:
            exit_x = a
            xs.append(a)
            ys.append(math.copysign(lim, b) if math.isfinite(b) else lim)
            break
        xs.append(a)
        ys.append(b)
    line, = ax.plot(xs, ys, **kw)
    if exit_x is not None:
        ax.plot([xs[-1]], [ys[-1]], marker="^" if ys[-1] > 0 else "v", ms=10, color=line.get_color(),
                ls="none", clip_on=False)
    return exit_x


# ---- figures -----------------------------------------------------------------------------------

def panel_pairs(plt, rows, w=6.4, h=3.5):
    """A figure with two stacked panels per (backend, plant): one column per plant, a pair of
    rows per backend (narrow enough to read inline in report.html). Returns (fig, {(backend,
    plant): (upper, lower)})."""
    keys = {(r["backend"], r["plant"]) for r in rows}
    bks = backends_of(rows)
    pls = [p for p in PLANTS if any(k[1] == p for k in keys)]
    fig, axes = plt.subplots(2 * len(bks), len(pls), figsize=(w * len(pls), h * 2 * len(bks)), squeeze=False)
    pairs = {}
    for bi, b in enumerate(bks):
        for pi, p in enumerate(pls):
            if (b, p) in keys:
                pairs[(b, p)] = (axes[2 * bi][pi], axes[2 * bi + 1][pi])
            else:
                axes[2 * bi][pi].axis("off")
                axes[2 * bi + 1][pi].axis("off")
    return fig, pairs


def fig_convergence(F, conv):
    plt = F.plt
    fig, pairs = panel_pairs(plt, conv)
    n_fail_all = 0
    for (b, p), (a0, a1) in sorted(pairs.items(), key=lambda kv: (kv[0][0] != "linear", kv[0])):
        series = defaultdict(list)
        status = {}
        for r in conv:
            if r["plant"] == p and r["backend"] == b:
                series[r["seed"]].append((r["k"], r["W_rel_err"], r["J_ratio_minus_1"]))
                status[r["seed"]] = r["status"]
        inf_j = False
        for si, (s, pts) in enumerate(sorted(series.items())):
            pts.sort()
            ok = is_ok(status[s])
            kw = dict(color=f"C{si}", marker="o", ms=4, ls="-", lw=1.5) if ok else fail_style()
            lab = f"seed {s}" if ok else f"seed {s}: {status_word(status[s])} after {plural(len(pts), 'episode')}"
            for ax, idx in ((a0, 1), (a1, 2)):
                xy = [(q[0], pos(abs(q[idx]) if idx == 2 else q[idx])) for q in pts]
                xy = [q for q in xy if q[1] is not None]
                ax.semilogy([q[0] for q in xy], [q[1] for q in xy], label=lab if ax is a0 else None, **kw)
                if not ok and xy and ax is a0:
                    ax.plot([xy[-1][0]], [xy[-1][1]], marker="X", ms=11, color="firebrick", ls="none")
            for q in pts:
                if not finite(q[2]):
                    mark_top(a1, q[0], color=FAIL_COLOR if not ok else f"C{si}")
                    inf_j = inf_j or []
                    inf_j.append(s)
        n_ok = sum(is_ok(s) for s in status.values())
        n_fail_all += len(status) - n_ok
        a0.set_title(f"{TITLE[p]} ({b})\n{title_counts(n_ok, len(status), status.values())}",
                     color="black" if n_ok == len(status) else "firebrick")
        a0.set_ylabel(r"$\Vert W_{k+1} - W^*\Vert \,/\,\Vert W^*\Vert $")
        a1.set_ylabel(r"$J(W_{k+1})\,/\,J^* - 1$")
        for ax in (a0, a1):
            ax.xaxis.get_major_locator().set_params(integer=True)
        a1.set_xlabel("episode k")
        a0.set_xlabel("episode k")
        handles, labels = a0.get_legend_handles_labels()
        if any(not is_ok(s) for s in status.values()):
            from matplotlib.lines import Line2D
            handles.append(Line2D([], [], marker="X", ms=10, color="firebrick", ls="none"))
            labels.append("where a failed run stopped")
            a0.text(0.02, 0.03, "× failed runs: last iterates, not results", transform=a0.transAxes, color="firebrick",
                    fontsize=10, va="bottom")
        if inf_j:
            from matplotlib.lines import Line2D
            a1.legend([Line2D([], [], marker="^", ms=8, color=FAIL_COLOR, ls="none")],
                      [f"J = ∞ for seed{'s' if len(set(inf_j)) > 1 else ''} {', '.join(map(str, sorted(set(inf_j))))} "
                       "(W not stabilising), off scale"],
                      loc="upper right")
        a0.legend(handles, labels, loc="best")
    fig.suptitle("Convergence of Algorithm 1 per seed; failed runs grey, dashed, ×: not results")
    F.add(fig, "fig_convergence",
          "Convergence: relative error of W and of the cost against the episode, per seed. Failed runs "
          f"(grey, dashed, ×; {n_fail_all} in all) are drawn apart and labelled with their status.",
          "Line plots of the relative error of W and of J against episode k, one panel pair per plant and backend; "
          f"{plural(n_fail_all, 'failed run')} {'is' if n_fail_all == 1 else 'are'} shown as grey dashed lines with x "
          "markers.")


def fig_heatmaps(F, heat, conv):
    plt = F.plt
    bks = backends_of(heat)
    rows_ = [(b, p) for b in bks for p in PLANTS if any(r["plant"] == p and r["backend"] == b for r in heat)]
    fig, axes = plt.subplots(len(rows_), 2, figsize=(12, 3.6 * len(rows_)), squeeze=False)
    left_out = []
    for ri, (b, p) in enumerate(rows_):
        mats = {}
        for m in ("W_star", "W_learned"):
            cells = [(r["i"], r["j"], r["value"]) for r in heat if r["plant"] == p and r["backend"] == b and r["matrix"] == m]
            if cells:
                ni = max(c[0] for c in cells) + 1
                nj = max(c[1] for c in cells) + 1
                M = [[float("nan")] * nj for _ in range(ni)]
                for i, j, v in cells:
                    M[i][j] = v
                mats[m] = M
        st, eps = run_status(conv, p, b)
        ws = mats.get("W_star")
        vmax = max((abs(v) for row in ws for v in row if finite(v)), default=1.0) if ws else 1.0
        vmax = vmax or 1.0
        im = None
        for mi, m in enumerate(("W_star", "W_learned")):
            ax = axes[ri][mi]
            M = mats.get(m)
            name = "W* (known model)" if m == "W_star" else "learned W (seed 1)"
            if M is None:
                panel_message(ax, f"{TITLE[p]} ({b}): no {name} in heatmap.csv")
                continue
            if m == "W_learned" and not is_ok(st):
                lmax = max((abs(v) for row in M for v in row if finite(v)), default=float("nan"))
                what = "its status is unknown (no convergence rows)" if st == "unknown" else \
                    f"seed 1 {status_word(st)} after {plural(eps, 'episode')}"
                panel_message(ax, f"{TITLE[p]} ({b}): learned W not shown —\n{what};\n"
                                  f"its last iterate is not a result\n(entries up to ±{lmax:.3g} vs ±{vmax:.3g} in W*)")
                ax.set_title(f"{TITLE[p]} ({b}): learned W — FAILED RUN", color="firebrick")
                left_out.append(f"{TITLE[p]} ({b})")
                continue
            im = ax.imshow(M, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto", interpolation="nearest")
            ttl = f"{TITLE[p]} ({b}): {name}"
            if m == "W_learned":
                err = [r["W_rel_err"] for r in conv if r["plant"] == p and r["backend"] == b and r["seed"] == 1]
                if err:
                    ttl += f"\nconverged, ‖W−W*‖/‖W*‖ = {err[-1]:.1e}"
            ax.set_title(ttl)
            nj = len(M[0])
            ax.set_xlabel(f"column j of Ω:  Ψ = 0–1 | ν = 2–3 | x = 4–{nj - 1}" if nj > 4 else "column j of Ω")
            ax.set_ylabel("network unit i")
            ax.grid(False)
            ax.xaxis.get_major_locator().set_params(integer=True)
            ax.yaxis.get_major_locator().set_params(integer=True)
            for xline in (1.5, 3.5):
                if xline < nj:
                    ax.axvline(xline, color="k", lw=1.2)
        if im is not None:
            cb = fig.colorbar(im, ax=list(axes[ri]), extend="both", shrink=0.9)
            cb.set_label("W_ij (same scale as W*)")
    note = f"; the learned W of {plural(len(left_out), 'failed run')} left out: {', '.join(left_out)}" if left_out else ""
    fig.suptitle("W* of the known model and the learned W (seed 1), on one colour scale per row" + ("\n" + note[2:] if note else ""))
    F.add(fig, "fig_heatmaps", "W* of the known model and the learned W of seed 1, on W*'s colour scale" + note + ".",
          "Heatmaps of the feedback matrices W* and learned W per plant and backend" +
          (f"; {plural(len(left_out), 'panel')} replaced by a note because the run failed" if left_out else ""))


def fig_activity(F, act, wel, conv):
    plt = F.plt
    fig, pairs = panel_pairs(plt, (act or []) + (wel or []), h=4.0)
    failed = []
    for (b, p), (a0, a1) in sorted(pairs.items(), key=lambda kv: (kv[0][0] != "linear", kv[0])):
        st, eps = run_status(conv, p, b)
        ok = is_ok(st)
        units = defaultdict(list)
        for r in act:
            if r["plant"] == p and r["backend"] == b:
                units[r["unit"]].append((r["t"], r["x"]))
        if not ok:
            failed.append(f"{TITLE[p]} ({b})")
            what = "status unknown" if st == "unknown" else f"seed 1 {status_word(st)} after {plural(eps, 'episode')}"
            panel_message(a0, f"x_t not shown:\n{what};\nits last W is not a result")
            a0.set_title(f"{TITLE[p]} ({b}): FAILED RUN", color="firebrick")
        else:
            for u, pts in sorted(units.items()):
                pts.sort()
                a0.plot([q[0] for q in pts], [q[1] for q in pts], lw=1.2)
            a0.set_title(f"{TITLE[p]} ({b}): network activity x_t\n(learned W, {len(units)} units)")
            a0.set_xlabel("t (control steps)")
            a0.set_ylabel("x_i (network state)")
        el = defaultdict(list)
        opt = {}
        for r in wel:
            if r["plant"] == p and r["backend"] == b:
                el[r["element"]].append((r["k"], r["value"]))
                opt[r["element"]] = r["optimum"]
        for ei, (name, pts) in enumerate(sorted(el.items())):
            pts.sort()
            kw = dict(marker="o", ms=3.5, ls="-") if ok else dict(marker="x", ms=5, ls="--", lw=1)
            a1.plot([q[0] for q in pts], [q[1] for q in pts], color=f"C{ei}", label=elem_label(name), **kw)
            a1.axhline(opt[name], color=f"C{ei}", ls=":", lw=1)
        a1.set_xlabel("episode k")
        a1.set_ylabel("element of W_k")
        if ok:
            a1.set_title(f"{TITLE[p]} ({b}): nine elements of W_k\n(dotted: W*)")
        else:
            a1.set_title(f"{TITLE[p]} ({b}): W_k of a FAILED run\n(seed 1 {status_word(st)}; dashed ×, dotted: W*)",
                         color="firebrick")
        a1.xaxis.get_major_locator().set_params(integer=True)
        kmax = max((q[0] for pts in el.values() for q in pts), default=1)
        a1.set_xlim(-0.5, max(kmax, 1) + 0.5)
        if el:
            a1.legend(ncol=3, fontsize=10, loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    note = f" The run of {', '.join(failed)} failed: its activity is left out and its iterates are dashed." if failed else ""
    F.add(fig, "fig_activity", "Network activity over the first 100 steps of the learned policy and nine elements of "
          "W_k against the episode, for every plant and backend." + note,
          "Line plots of network unit activity over time and of nine elements of W_k against episode" +
          (f"; {plural(len(failed), 'failed run')} marked" if failed else ""))


def fig_trajectories(F, traj, conv):
    plt = F.plt
    bks = backends_of(traj)
    fig, axes = plt.subplots(1, 3, figsize=(16, 6.5))
    ls_of = {"learned": "-", "optimal": "--"}
    not_drawn = []
    for bi, b in enumerate(bks):
        for c in ("learned", "optimal"):
            for p in PLANTS:
                pts = [(r["time"], r["q1"], r["q2"]) for r in traj if r["plant"] == p and r["backend"] == b and r["controller"] == c]
                if not pts:
                    continue
                if c == "learned":
                    st, eps = run_status(conv, p, b)
                    if not is_ok(st):
                        not_drawn.append((p, b, st, eps))
                        continue
                okt, why = task_check(p, pts)
                lab = f"{c} ({b})" + ("" if okt else f" — fails task: {why}")
                color = f"C{2 * bi + (c == 'optimal')}"
                if p == "pointmass":
                    axes[0].plot([q[1] for q in pts], [q[2] for q in pts], ls_of[c], color=color, lw=1.8, label=lab)
                else:
                    axes[1].plot([q[0] for q in pts], [q[2] for q in pts], ls_of[c], color=color, lw=1.8, label=lab)
                    axes[2].plot([q[0] for q in pts], [q[1] for q in pts], ls_of[c], color=color, lw=1.8, label=lab)
    axes[0].plot([0], [0], "ko", label="start")
    axes[0].plot([PM_TARGET[0]], [PM_TARGET[1]], "r*", ms=14, label="target")
    axes[0].set_title("point mass: path in the plane")
    axes[0].set_xlabel("p1 (m)")
    axes[0].set_ylabel("p2 (m)")
    axes[1].set_title("cart-pole: θ(t) from θ0 = 5°")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("θ (deg)")
    axes[1].axhspan(-TASK_THETA_MAX_DEG, TASK_THETA_MAX_DEG, color="0.9", zorder=0, label="task band |θ| ≤ 10°")
    axes[2].set_title("cart-pole: cart position p(t)")
    axes[2].set_xlabel("time (s)")
    axes[2].set_ylabel("p (m)")
    for p, b, st, eps in not_drawn:
        what = "status unknown" if st == "unknown" else f"{status_word(st)} after {plural(eps, 'episode')}"
        for ax in ([axes[0]] if p == "pointmass" else [axes[1], axes[2]]):
            ax.plot([], [], label=f"learned ({b}): NOT DRAWN — run {what}", **fail_style())
    for ax in axes:
        # Below the axes: inside, "best" still sat over the tick labels of p(t).
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=10, frameon=False)
    if not_drawn:
        fig.suptitle(f"Learned and optimal policies from the task's start; {plural(len(not_drawn), 'failed learned run')} "
                     "left out (see legend)", color="firebrick")
    F.add(fig, "fig_trajectories",
          "Trajectories of the learned (seed 1) and the optimal policy from the task's start." +
          (f" {plural(len(not_drawn), 'learned run')} failed and {'is' if len(not_drawn) == 1 else 'are'} not drawn: " +
           "; ".join(f"{TITLE[p]} ({b}) {status_word(st)}" for p, b, st, _ in not_drawn) + "." if not_drawn else ""),
          "Point-mass path, cart-pole angle and cart position against time for the learned and optimal policies")


def _outcome_panels(plt, fig, gs_top, gs_bottom, rows, xkey, series, xfmt, sharex=True):
    """Top: the final error of the converged runs (a point per run, line through the medians)
    on a categorical x axis (one column per setting tried); bottom: the outcome grid with the
    failed runs counted by status. Returns (top axes, bottom axes, failed-run count)."""
    a_err = fig.add_subplot(gs_top)
    a_grid = fig.add_subplot(gs_bottom, sharex=a_err if sharex else None)
    xs = sorted({r[xkey] for r in rows})
    cells = {}
    n_fail = 0
    for si, (p, b) in enumerate(series):
        srows = [r for r in rows if r["plant"] == p and r["backend"] == b]
        color = f"C{si}"
        mk = "o" if b == "linear" else "s"
        px, py, mx, my = [], [], [], []
        for ci, x in enumerate(xs):
            rs = [r for r in srows if r[xkey] == x]
            cells[(si, ci)] = [r["status"] for r in rs]
            ok, bad = split_ok(rs)
            n_fail += len(bad)
            vals = [v for v in (pos(r["W_rel_err"]) for r in ok) if v is not None]
            off = 0.08 * (si - (len(series) - 1) / 2)
            px += [ci + off] * len(vals)
            py += vals
            if vals:
                mx.append(ci + off)
                my.append(statistics.median(vals))
        a_err.semilogy(px, py, mk, color=color, ms=5, alpha=0.55, ls="none")
        a_err.semilogy(mx, my, "-", marker=mk, ms=6, color=color, lw=1.6, label=f"{TITLE[p]} ({b})")
    status_grid(a_grid, [f"{TITLE[p]} ({b})" for p, b in series], xs, cells, [xfmt(x) for x in xs])
    plt.setp(a_err.get_xticklabels(), visible=False)
    a_err.set_ylabel(r"final $\Vert W - W^*\Vert \,/\,\Vert W^*\Vert $" + "\n(converged runs only)")
    a_err.legend(loc="best", fontsize=10)
    return a_err, a_grid, xs, n_fail


def fig_episode_length(F, el, thr):
    plt = F.plt
    series = [(p, b) for b in backends_of(el) for p in PLANTS if any(r["plant"] == p and r["backend"] == b for r in el)]
    fig = plt.figure(figsize=(13, 15))
    gs = fig.add_gridspec(3, 1, height_ratios=[2.6, 0.25 + 0.3 * max(len(series), 1), 2.6])
    n_fail = 0
    if el:
        a_err, a_grid, xs, n_fail = _outcome_panels(plt, fig, gs[0, 0], gs[1, 0], el, "T_over_p", series, lambda x: f"{x:g}")
        i1 = next((i for i, x in enumerate(xs) if x >= 1), None)
        if i1 is not None:
            for ax in (a_err, a_grid):
                ax.axvline(i1 - 0.5, color="k", ls=":", lw=1.5)
            a_err.annotate("T = p", (i1 - 0.5, 1), xycoords=("data", "axes fraction"), xytext=(4, -14),
                           textcoords="offset points", fontsize=10)
        a_err.set_title("Episode length: error of the runs that converged (top),\noutcome of every run (bottom)")
        a_grid.set_xlabel("T / p   (p = number of Q-function features)\n" + STATUS_LEGEND, fontsize=10)
    a_thr = fig.add_subplot(gs[2, 0])
    markers = {"exact": ("o", "smallest converging T = p (T = p − 1 fails)"),
               "le": ("v", "converges already at T = p − 1: smallest T ≤ p − 1"),
               "gt": ("^", "fails at T = p: smallest T > p")}
    for pi_, p in enumerate(PLANTS):
        rows = [r for r in thr if r["plant"] == p]
        by = defaultdict(dict)
        for r in rows:
            by[r["n"]][r["T_minus_p"]] = r
        for kind in ("exact", "le", "gt"):
            xs_, ys = [], []
            for n, m in sorted(by.items()):
                at, below = m.get(0), m.get(-1)
                if at is None:
                    continue
                if not is_ok(at["status"]):
                    k = "gt"
                elif below is not None and is_ok(below["status"]):
                    k = "le"
                else:
                    k = "exact"
                if k == kind:
                    xs_.append(n + 0.18 * (pi_ - 0.5))
                    ys.append(at["p"] - (1 if k == "le" else 0))
            if xs_:
                mk, txt = markers[kind]
                a_thr.plot(xs_, ys, mk, ms=8, color=f"C{pi_}", mfc="none" if kind != "exact" else f"C{pi_}",
                           ls="none", label=f"{TITLE[p]}: {txt}")
    ns = sorted({r["n"] for r in thr})
    if ns:
        nn = [ns[0] + (ns[-1] - ns[0]) * i / 200 for i in range(201)]
        a_thr.plot(nn, [(4 + 2 * n) * (5 + 2 * n) / 2 for n in nn], "k:", lw=1.2,
                   label="p = (4+2n)(5+2n)/2  (features of [Ω; u])")
    a_thr.set_xlabel("network size n (units)")
    a_thr.set_ylabel("episode length T (steps)")
    a_thr.set_title("Smallest T that converges against n\n(T = p − 1 and T = p tried for each n)")
    a_thr.legend(loc="upper left", fontsize=10)
    F.add(fig, "fig_episode_length",
          "Episode length: the final error of the runs that converged against T/p (top left), the outcome of every run "
          f"(bottom left; {plural(n_fail, 'failed run')}, counted by status and never plotted as an error), and the threshold "
          "T = p against the network size n.",
          "Final error against T over p for converged runs, a grid of run outcomes per setting, and the smallest "
          "converging episode length against network size")


def fig_discount(F, costs, disc):
    plt = F.plt
    import matplotlib.colors as mcolors
    bks = backends_of(costs)
    pls = [p for p in PLANTS if any(r["plant"] == p for r in costs)]
    cols = [(b, p) for b in bks for p in pls if any(r["plant"] == p and r["backend"] == b for r in costs)]
    fig, grid = plt.subplots(len(bks), len(pls), figsize=(6.0 * len(pls) + 1.2, 4.4 * len(bks)), squeeze=False)
    axes = [[grid[bks.index(b)][pls.index(p)] for b, p in cols]]
    gammas = sorted({r["gamma"] for r in costs})
    cmap = plt.get_cmap("viridis", len(gammas))
    task = {(r["plant"], r["backend"], r["gamma"]): r["W_star_task_success"] for r in disc}
    nfail = 0
    for ci, (b, p) in enumerate(cols):
        ax = axes[0][ci]
        by = defaultdict(list)
        for r in costs:
            if r["plant"] == p and r["backend"] == b:
                by[r["gamma"]].append((r["t"], r["cost"]))
        horizon = 150 if p == "pointmass" else 60
        fails = []
        for g in sorted(by):
            pts = sorted(by[g])[:horizon]
            xy = [(q[0], pos(q[1], 1e-12)) for q in pts if pos(q[1], 1e-12) is not None]
            ok = task.get((p, b, g), 1)
            if not ok:
                fails.append(g)
            ax.semilogy([q[0] for q in xy], [q[1] for q in xy], color=cmap(gammas.index(g)), lw=1.6,
                        ls="-" if ok else "--")
            if xy and len(pts) < horizon and len(by[g]) < max(len(v) for v in by.values()):
                ax.plot([xy[-1][0]], [xy[-1][1]], "X", ms=10, color=cmap(gammas.index(g)), mec="firebrick")
        nfail += len(fails)
        ax.set_title(f"{TITLE[p]} ({b})" + (f"\nW*_γ fails the task for γ ≤ {max(fails):g}" if fails and
                                             all(g <= max(fails) for g in fails) and
                                             all(task.get((p, b, g), 1) for g in by if g > max(fails)) else
                                             (f"\nW*_γ fails the task for {len(fails)} γ" if fails else
                                              "\nW*_γ does the task for every γ")))
        ax.set_xlabel(f"t (control steps, first {horizon})")
        ax.set_ylabel("running cost Ω′QΩ + u′Ru")
        ax.set_yscale("log")
    fig.suptitle("Running cost of W*_γ from the task's start\nsolid: W*_γ does the task; dashed: it fails the task "
                 "check; ×: the episode diverged there")
    norm = mcolors.BoundaryNorm(list(range(len(gammas) + 1)), len(gammas))
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=[a for row in grid for a in row], ticks=[i + 0.5 for i in range(len(gammas))], shrink=0.8)
    cb.ax.minorticks_off()
    cb.ax.set_yticklabels([f"{g:g}" for g in gammas])
    cb.set_label("discount γ")
    F.add(fig, "fig_discount", "Running cost of W*_γ (the known-model optimum for discount γ) on the task, for every "
          f"γ, plant and backend; dashed: W*_γ fails the task check ({nfail} in all).",
          "Log-scale running cost against time for each discount gamma; dashed lines fail the task")


def _noise_spread(nrows, nw, p, b):
    """Spread of the learned W over noise seeds on one problem, per σ²: {σ²: (problem seed,
    [converged rows], [failed rows], max over the nine elements of std_ij / max|W*_ij|)}."""
    out = {}
    rows = [r for r in nrows if r["plant"] == p and r["backend"] == b]
    for s2 in sorted({r["sigma2"] for r in rows}):
        rs = [r for r in rows if r["sigma2"] == s2]
        ok, bad = split_ok(rs)
        okseeds = {(r["problem_seed"], r["noise_seed"]) for r in ok}
        el = defaultdict(list)
        scale = 0.0
        for r in nw:
            if r["plant"] == p and r["backend"] == b and r["sigma2"] == s2 and (r["problem_seed"], r["noise_seed"]) in okseeds:
                el[r["element"]].append(r["value"])
                scale = max(scale, abs(r["optimum"]))
        sd = max((statistics.pstdev(v) for v in el.values() if len(v) > 1), default=float("nan"))
        out[s2] = (sorted({r["problem_seed"] for r in rs}), ok, bad, sd / scale if scale else float("nan"))
    return out


def fig_exploration(F, ex, exw, nrows, nw):
    plt = F.plt
    series = [(p, b) for b in backends_of(ex) for p in PLANTS if any(r["plant"] == p and r["backend"] == b for r in ex)]
    fig = plt.figure(figsize=(13, 15))
    gs = fig.add_gridspec(3, 2, height_ratios=[2.6, 0.25 + 0.3 * max(len(series), 1), 3.6])
    a_err, a_grid, _, n_fail = _outcome_panels(plt, fig, gs[0, :], gs[1, :], ex, "sigma2", series, lambda x: f"{x:g}")
    a_err.set_title("Final error against σ² (a point per seed;\neach seed draws its own b: a different problem)")
    a_grid.set_xlabel("exploration variance σ²\n" + STATUS_LEGEND, fontsize=10)
    have_noise = bool(nrows) and bool(nw)
    left_out = 0
    for pi, p in enumerate(PLANTS):
        ax = fig.add_subplot(gs[2, pi])
        if have_noise:
            nn, bad_here = 0, 0
            for bi, b in enumerate(backends_of(nrows)):
                sp = _noise_spread(nrows, nw, p, b)
                if not sp:
                    continue
                xs = sorted(sp)
                pts = [(x, sp[x][3]) for x in xs if finite(sp[x][3])]
                ax.loglog([q[0] for q in pts if q[1] > 0], [q[1] for q in pts if q[1] > 0], "o-",
                          color=f"C{bi}", label=f"{b}: problem seed {', '.join(map(str, sp[xs[0]][0]))}")
                zeros = [q[0] for q in pts if q[1] == 0]
                if zeros:  # no spread at all: below any log axis, marked at its bottom edge
                    import matplotlib.transforms as mtrans
                    tr = mtrans.blended_transform_factory(ax.transData, ax.transAxes)
                    ax.plot(zeros, [0.03] * len(zeros), "v", ms=9, color=f"C{bi}", transform=tr, clip_on=False,
                            ls="none", label=f"{b}: spread exactly 0 (off the log scale)")
                for x in xs:
                    left_out += len(sp[x][2])
                    bad_here += len(sp[x][2])
                nn = max(nn, max(len(v[1]) + len(v[2]) for v in sp.values()))
            ax.set_xlabel("exploration variance σ²")
            ax.set_ylabel(r"spread over noise seeds: $\max_{ij}\,\mathrm{std}(W_{ij})\,/\,\max_{ij}|W^*_{ij}|$")
            ax.set_title(f"{TITLE[p]}: one problem (same b), {nn} noise seeds per σ²\n(converged runs; "
                         f"{plural(bad_here, 'failed run')} left out)")
            ax.legend(loc="best", fontsize=10)
            continue
        # Without one-problem data: show what the seeds differ in — their problems (b, hence W*).
        n_here = 0
        for bi, b in enumerate(backends_of(exw)):
            rows = [r for r in exw if r["plant"] == p and r["backend"] == b and r["element"] == "W0_0"]
            st = {(r["sigma2"], r["seed"]): r["status"] for r in ex if r["plant"] == p and r["backend"] == b}
            for k, sd in enumerate(sorted({r["seed"] for r in rows})):
                rs = sorted((r["sigma2"], r["value"], r["optimum"]) for r in rows if r["seed"] == sd)
                col = f"C{k % 10}"
                okp = [(x, v) for x, v, _ in rs if is_ok(st.get((x, sd), "unknown"))]
                n_here += len(rs) - len(okp)
                ax.axhline(rs[0][2], color=col, ls=":" if b == "linear" else "--", lw=1.2)
                ax.plot([q[0] * (1.15 if b != "linear" else 1) for q in okp], [q[1] for q in okp],
                        "o" if b == "linear" else "s", color=col, ms=7, mfc=col if b == "linear" else "none", mew=1.5,
                        ls="none", label=f"seed {sd} ({b}); {'dotted' if b == 'linear' else 'dashed'}: its W*[0,0]")
        left_out += n_here
        ax.set_xscale("log")
        ax.set_xlabel("exploration variance σ²")
        ax.set_ylabel("learned W[0,0]  (Ψ1 → input of unit 0)")
        ax.set_title(f"{TITLE[p]}: learned W[0,0] per seed"
                     + (f"\n(converged runs; {plural(n_here, 'failed run')} left out)" if n_here else "\n(converged runs)") +
                     "\nits spread across seeds is that of their optima W*\n(each seed has its own b), not an effect of σ²")
        ax.legend(loc="best", fontsize=10)
    F.add(fig, "fig_exploration",
          "Exploration σ²: final error per seed (each seed is its own problem, with its own readout b) and the outcome "
          f"of every run ({plural(n_fail, 'failed run')}, counted by status, never plotted as errors). " +
          ("Right: the spread of the learned W across exploration-noise seeds on one problem (same b)"
           f"; {plural(left_out, 'failed run')} left out of it." if have_noise else
           "Right: learned W[0,0] per seed against that seed's own W*[0,0] "
           f"({plural(left_out, 'failed run')} left out): the seeds' spread is the spread of their problems, so it says nothing "
           "about σ². The spread over noise seeds on one problem is not in these CSVs."),
          "Final error against exploration variance per seed, a grid of run outcomes, and learned W[0,0] per seed "
          "against each seed's own optimum")


def lesion_outcomes(les, ltraj, lruns):
    """{(plant, backend, timing): (ok, reason)} for the lesion-timing runs. From lesion_runs.csv
    (status, task_success) when present; otherwise inferred: a run with no W_k rows failed before
    its first episode completed, one whose rows stop before the lesion was applied ended there,
    and one whose relearned W fails the task check on the lesioned plant failed."""
    out = {}
    keys = {(r["plant"], r["backend"], r["timing"]) for r in les} | {(r["plant"], r["backend"], r["timing"]) for r in ltraj}
    by = defaultdict(list)
    for r in les:
        by[(r["plant"], r["backend"], r["timing"])].append(r)
    tr = defaultdict(list)
    for r in ltraj:
        tr[(r["plant"], r["backend"], r["timing"], r["condition"])].append((r["t"], r["time"], r["q1"], r["q2"]))
    runs = {(r["plant"], r["backend"], r["timing"]): r for r in lruns}
    for key in keys:
        if key in runs:
            r = runs[key]
            ok = is_ok(r["status"]) and bool(r["task_success"])
            why = status_word(r["status"]) if not is_ok(r["status"]) else ("relearned W fails the task" if not ok else "")
            out[key] = (ok, why)
            continue
        rows = sorted(by.get(key, []), key=lambda r: r["k"])
        full = len(tr.get(key[:3] + ("intact",), [])) or None
        relearned = [q[1:] for q in sorted(tr.get(key[:3] + ("lesioned_relearned",), []))]
        ok_t, why_t = task_check(key[0], relearned, full) if relearned else (False, "no relearned trajectory")
        if not rows:
            out[key] = (False, "no episode completed after the lesion")
        elif not any(r["lesioned"] for r in rows):
            out[key] = (False, f"no W_k after the lesion: the run ended at k = {rows[-1]['k']}")
        elif not ok_t:
            out[key] = (False, f"relearned W fails the task: {why_t}")
        else:
            out[key] = (True, "")
    return out


def fig_lesions(F, les, ltraj, lruns):
    plt = F.plt
    from matplotlib.lines import Line2D
    bks = backends_of(les or ltraj)
    # Per plant: the two distance panels, their legend, the trajectory panels (one per backend)
    # and theirs; two columns, so that the figure reads inline in report.html.
    fig = plt.figure(figsize=(13, 25))
    gs = fig.add_gridspec(8, 2, height_ratios=[3, 1.3, 3, 1.0] * 2)
    axes, leg_axes = [], []
    for pi in range(2):
        r0 = 4 * pi
        axes.append([fig.add_subplot(gs[r0, 0]), fig.add_subplot(gs[r0, 1])] +
                    [fig.add_subplot(gs[r0 + 2, c]) for c in range(len(bks))])
        row = [fig.add_subplot(gs[r0 + 1, :])] + [fig.add_subplot(gs[r0 + 3, c]) for c in range(len(bks))]
        for a in row:
            a.axis("off")
        leg_axes.append(row)
    outcome = lesion_outcomes(les, ltraj, lruns)
    n_failed = sum(1 for v in outcome.values() if not v[0])
    for pi, p in enumerate(PLANTS):
        handles = []
        for ti, tm in enumerate(TIMINGS):
            for b in bks:
                key = (p, b, tm)
                if key not in outcome:
                    continue
                ok, why = outcome[key]
                rows = sorted((r for r in les if (r["plant"], r["backend"], r["timing"]) == key), key=lambda r: r["k"])
                mk = "o" if b == "linear" else "s"
                kw = dict(color=f"C{ti}", marker=mk, ms=5, ls="-" if b == "linear" else "-.", lw=1.6)
                if not ok:
                    kw.update(mfc="none", ls="--", lw=1.1)
                lab = f"lesion {TIMING_WORDS[tm]} ({b})" + ("" if ok else f":\n  FAILED — {why}")
                for col, name in ((0, "rel_to_intact_opt"), (1, "rel_to_lesioned_opt")):
                    xy = [(r["k"], pos(r[name])) for r in rows if pos(r[name]) is not None]
                    if xy:
                        axes[pi][col].semilogy([q[0] for q in xy], [q[1] for q in xy], **kw)
                        if not ok:
                            axes[pi][col].plot([xy[-1][0]], [xy[-1][1]], "X", ms=11, color="firebrick", ls="none")
                handles.append(Line2D([], [], label=lab + ("" if rows else " (no W_k to plot)"), **kw))
        for col, (ttl, yl) in enumerate([("distance to the intact optimum", r"$\Vert W_k - W^*_{\mathrm{intact}}\Vert \,/\,\Vert W^*_{\mathrm{intact}}\Vert $"),
                                         ("distance to the lesioned optimum", r"$\Vert W_k - W^*_{\mathrm{lesioned}}\Vert \,/\,\Vert W^*_{\mathrm{lesioned}}\Vert $")]):
            ax = axes[pi][col]
            ax.set_title(f"{TITLE[p]}: {ttl}\n(50 % of the units lesioned)")
            ax.set_ylabel(yl)
            ax.set_xlabel("episode k")
            ax.axvline(5, color="0.4", ls=":", lw=1)
            ax.xaxis.get_major_locator().set_params(integer=True)
        if any(not v[0] for k, v in outcome.items() if k[0] == p):
            handles.append(Line2D([], [], marker="X", ms=10, color="firebrick", ls="none", label="last W_k of a failed run"))
        handles.append(Line2D([], [], color="0.4", ls=":", label="k1 = 5"))
        leg_axes[pi][0].legend(handles=handles, loc="upper left", ncol=2, fontsize=10, frameon=False)
        # Trajectories with the lesion at k1 = 5, one panel per backend.
        for bi, b in enumerate(bks):
            ax = axes[pi][2 + bi]
            curves = []
            full = len([1 for r in ltraj if (r["plant"], r["backend"], r["timing"], r["condition"]) == (p, b, "k1", "intact")])
            for ci, (cond, lab) in enumerate([("intact", "intact plant, W*"), ("lesioned_not_relearned", "lesioned, W* (not relearned)"),
                                              ("lesioned_relearned", "lesioned, relearned W")]):
                pts = sorted((r["t"], r["time"], r["q1"], r["q2"]) for r in ltraj
                             if (r["plant"], r["backend"], r["timing"], r["condition"]) == (p, b, "k1", cond))
                if pts:
                    okt, why = task_check(p, [q[1:] for q in pts], full or None)
                    curves.append((ci, lab, [q[1:] for q in pts], okt, why))
            if p == "cartpole":
                ok_max = max((abs(q[2]) for c in curves if c[3] for q in c[2]), default=TASK_THETA_MAX_DEG)
                lim = min(max(1.3 * ok_max, 12.0), 1.1 * FALL_ANGLE_DEG)
                for ci, lab, pts, okt, why in curves:
                    clipped_plot(ax, [q[0] for q in pts], [q[2] for q in pts], lim, color=f"C{ci + 3}",
                                 ls="-" if okt else "--", lw=1.8, label=lab + ("" if okt else f":\n  fails task ({why})"))
                ax.set_ylim(-lim * 1.08, lim * 1.08)
                ax.axhspan(-TASK_THETA_MAX_DEG, TASK_THETA_MAX_DEG, color="0.92", zorder=0, label="task band |θ| ≤ 10°")
                ax.set_ylabel("θ (deg)")
                tmax = max((q[0] for c in curves for q in c[2]), default=10.0)
                ax.set_xlim(0, min(tmax, 15.0))
                ax.set_xlabel("time (s)" + (f", first 15 of {tmax:g} s" if tmax > 15 else ""))
                ax.set_title(f"{TITLE[p]} ({b}): θ(t), lesion at k1 = 5\n(▲▼: where a curve leaves the plot)")
            else:
                for ci, lab, pts, okt, why in curves:
                    ax.plot([q[1] for q in pts], [q[2] for q in pts], color=f"C{ci + 3}", ls="-" if okt else "--", lw=1.8,
                            label=lab + ("" if okt else f":\n  fails task ({why})"))
                ax.plot([0], [0], "ko", label="start")
                ax.plot([PM_TARGET[0]], [PM_TARGET[1]], "r*", ms=13, label="target")
                ax.set_xlabel("p1 (m)")
                ax.set_ylabel("p2 (m)")
                ax.set_title(f"{TITLE[p]} ({b}): path, lesion at k1 = 5")
            h, l_ = ax.get_legend_handles_labels()
            leg_axes[pi][1 + bi].legend(h, l_, loc="upper left", fontsize=10, frameon=False)
    F.add(fig, "fig_lesions",
          "Lesions of 50 % of the units before learning, at k1 = 5 and after convergence: distance of W_k to the intact "
          f"and to the lesioned optimum, and the trajectories with the lesion at k1 = 5. {plural(n_failed, 'lesion run')} "
          "failed (hollow, dashed, red × at its last W_k; the reason in the legend" +
          ("" if lruns else ", inferred from the CSVs: lesion_timing.csv has no status column") + ").",
          "Distance of W_k to the intact and the lesioned optimum against episode for three lesion timings, and "
          "trajectories of the intact, lesioned and relearned policies")


def gap_name(c):
    names = {"W_star_paper": "W* of the paper's Euler model", "W_star_mujoco": "W* of MuJoCo's linearisation",
             "learned_linear": "W learned on the linear model"}
    if c.startswith("learned_mujoco_"):
        return f"W learned on MuJoCo (θ0 ≤ {c[len('learned_mujoco_'):].replace('deg', '°')})"
    return names.get(c, c)


def gap_basins(rows):
    """{(controller, plant): (basin or None, censored)} and the end of the θ0 grid."""
    by = defaultdict(list)
    for r in rows:
        by[(r["controller"], r["plant"])].append((r["theta0_deg"], bool(r["success"])))
    grid_end = max((r["theta0_deg"] for r in rows), default=None)
    return {k: basin(v) for k, v in by.items()}, grid_end


def fmt_basin(b, grid_end):
    val, censored = b
    if val is None:
        return "none (fails from θ0 = 0°)"
    return fmt_censored(val, grid_end if censored else None, "g", "°")


def fig_gap(F, gap, gtraj):
    plt = F.plt
    fig = plt.figure(figsize=(13, 12.5))
    gs = fig.add_gridspec(2, 2, height_ratios=[1.1, 1])
    ax = fig.add_subplot(gs[0, :])
    basins, grid_end = gap_basins(gap)
    ctrls = sorted({r["controller"] for r in gap})
    labels = []
    y = 0
    for ci, c in enumerate(ctrls):
        for pl in ("linear", "mujoco"):
            pts = sorted((r["theta0_deg"], r["success"]) for r in gap if r["controller"] == c and r["plant"] == pl)
            if not pts:
                continue
            ok = [q[0] for q in pts if q[1]]
            bad = [q[0] for q in pts if not q[1]]
            ax.plot(ok, [y] * len(ok), "s", ms=5, color=f"C{ci}", ls="none")
            ax.plot(bad, [y] * len(bad), "x", ms=5, color=FAIL_COLOR, ls="none")
            b = basins[(c, pl)]
            txt = "basin " + fmt_basin(b, grid_end)
            if b[1]:
                ax.annotate("", (grid_end * 1.07, y), xytext=(grid_end, y),
                            arrowprops=dict(arrowstyle="-|>", color=f"C{ci}", lw=1.5), annotation_clip=False)
            ax.annotate(txt, (grid_end * 1.08, y), xytext=(4, 0), textcoords="offset points", va="center", fontsize=10,
                        annotation_clip=False)
            labels.append((y, f"{gap_name(c)}\non {'MuJoCo' if pl == 'mujoco' else 'the linear model'}"))
            y -= 1
    from matplotlib.lines import Line2D
    ax.set_yticks([q[0] for q in labels])
    ax.set_yticklabels([q[1] for q in labels], fontsize=10)
    ax.set_xlabel("initial angle θ0 (deg)")
    ax.set_xlim(-0.02 * (grid_end or 1), grid_end * 1.36 if grid_end else 1)
    ax.grid(axis="y", alpha=0)
    ax.set_title("Which starts θ0 balance?  ■ balanced, × lost\n(basin ≥ x, arrow: every start of the grid balanced)")
    ax.legend([Line2D([], [], marker="s", color="C0", ls="none"), Line2D([], [], marker="x", color=FAIL_COLOR, ls="none")],
              ["balanced (|θ_T| ≤ 0.5°, never past the fall angle)", "lost (fell, diverged or not settled)"],
              loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=10, frameon=False)
    for k, pl in enumerate(("mujoco", "linear")):
        a = fig.add_subplot(gs[1, k])
        starts = sorted({r["theta0_deg"] for r in gtraj if r["controller"] == "W_star_mujoco" and r["plant"] == pl})
        cmap = plt.get_cmap("viridis", max(len(starts), 2))
        fell = 0
        for i, th in enumerate(starts):
            pts = sorted((r["time"], r["theta_deg"]) for r in gtraj
                         if r["controller"] == "W_star_mujoco" and r["plant"] == pl and r["theta0_deg"] == th)
            succ = [r["success"] for r in gap if r["controller"] == "W_star_mujoco" and r["plant"] == pl and r["theta0_deg"] == th]
            ok = bool(succ[0]) if succ else True
            lab = f"θ0 = {th:g}°" + ("" if ok else f": lost at t = {pts[-1][0]:g} s")
            exit_x = clipped_plot(a, [q[0] for q in pts], [q[1] for q in pts], 1.1 * FALL_ANGLE_DEG, color=cmap(i),
                                  lw=1.6, ls="-" if ok else "--", label=lab)
            if not ok:
                fell += 1
                if exit_x is None:
                    a.plot([pts[-1][0]], [pts[-1][1]], "X", ms=10, color="firebrick")
        for s in (1, -1):
            a.axhline(s * FALL_ANGLE_DEG, color="firebrick", ls=":", lw=1)
        a.set_ylim(-1.15 * FALL_ANGLE_DEG, 1.15 * FALL_ANGLE_DEG)
        tmax = max((r["time"] for r in gtraj), default=10.0)
        a.set_xlim(0, min(10.0, tmax))
        a.set_xlabel("time (s)" + (f", first 10 of {tmax:g} s" if tmax > 10 else ""))
        a.set_ylabel("θ (deg)")
        a.set_title(f"θ(t) under W* of MuJoCo's linearisation\non {'MuJoCo' if pl == 'mujoco' else 'the linear model'}:"
                    f" {fell} of {len(starts)} starts lost (dashed)")
        a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=10, frameon=False)
    F.add(fig, "fig_gap",
          "The nonlinear gap: for each controller and plant, which starts θ0 balance (■) and which are lost (×), with "
          "the basin (≥ where every start of the grid balances); θ(t) under W* of MuJoCo's linearisation from several "
          "starts (dotted red: the fall angle; lost starts dashed, × where the episode ended).",
          "Basin chart of balanced and lost initial angles per controller and plant, and pendulum angle trajectories")


def fig_samples(F, runs):
    plt = F.plt
    bks = sorted({k[1] for k in runs}, key=lambda b: (b != "linear", b))
    fig, axes = plt.subplots(len(bks), 2, figsize=(13, 4.4 * len(bks)), squeeze=False)
    labelled = set()
    # How many seeds of each (plant, backend, strategy) reach 1e-8: said in the legend, so that
    # a curve that stalls above the line is not read as a result that got there.
    reached = defaultdict(lambda: [0, 0])
    for (p_, b_, st, sd), pts in runs.items():
        reached[(p_, b_, st)][1] += 1
        reached[(p_, b_, st)][0] += any(pos(q[1]) is not None and pos(q[1]) <= 1e-8 for q in pts)
    for (p_, b_, st, sd), pts in sorted(runs.items()):
        ax = axes[bks.index(b_)][PLANTS.index(p_)]
        pts = sorted(pts)
        k, n = reached[(p_, b_, st)]
        lab = ((("sample reuse (LSPI)" if st == "reuse" else "Algorithm 1") + f": {k}/{n} seeds reach 1e-8")
               if (p_, b_, st) not in labelled else None)
        labelled.add((p_, b_, st))
        xy = [(q[0], pos(q[1])) for q in pts if pos(q[1]) is not None]
        # Both solid with markers: dashed lines mean failed runs elsewhere in this report.
        ax.loglog([q[0] for q in xy], [q[1] for q in xy], "-o" if st == "reuse" else "-s",
                  color="C1" if st == "reuse" else "C0", ms=3, alpha=0.8, label=lab)
    for bi, b_ in enumerate(bks):
        for i, p_ in enumerate(PLANTS):
            ax = axes[bi][i]
            ax.axhline(1e-8, color="k", ls=":", lw=1, label="1e-8")
            ax.set_title(f"{TITLE[p_]} ({b_}): accuracy vs environment steps, all seeds")
            ax.set_xlabel("environment steps")
            ax.set_ylabel("‖W − W*‖ / ‖W*‖")
            ax.legend(loc="best", fontsize=10)
    F.add(fig, "fig_samples", "Beyond the paper: environment steps against accuracy, Algorithm 1 and sample reuse, "
          "every seed.", "Log-log accuracy against environment steps for Algorithm 1 and sample reuse")


# ---- claims ------------------------------------------------------------------------------------

def claims_convergence(conv, t, manifest=None):
    out = []
    # The cart-pole's training range θ0 ~ U(−θmax, θmax) per "plant,backend" where a run set
    # records it (epinet demo); otherwise the paper's 10°.
    theta_max = (manifest or {}).get("theta0_max_deg", {})
    final = defaultdict(dict)
    for r in conv:
        key = (r["plant"], r["backend"])
        prev = final[key].get(r["seed"])
        if prev is None or r["k"] >= prev["k"]:
            final[key][r["seed"]] = r
    order = sorted(final, key=lambda k: (k[1] != "linear", k[1], PLANTS.index(k[0]) if k[0] in PLANTS else 9))
    for (p, b) in order:
        seeds = final[(p, b)]
        runs = [(r["status"], r["k"] + 1, r["W_rel_err"]) for r in seeds.values()]
        ok = [x for x in runs if is_ok(x[0])]
        worst = max((x[2] for x in ok), default=float("nan"))
        measured = summarize_runs(runs)
        if ok and len(ok) == len(runs):
            word = "confirmed" if worst <= 1e-8 else ("confirmed approximately" if worst <= 1e-2 else "not reproduced")
            detail = "" if word == "confirmed" else f"worst converged error {worst:.1e}"
        elif ok:
            word = "partly"
            detail = f"{len(runs) - len(ok)} of {len(runs)} seeds failed: {fmt_failures([x[0] for x in runs])}"
        else:
            word, detail = "not reproduced", f"no seed converged: {fmt_failures([x[0] for x in runs])}"
        trained_at = theta_max.get(f"{p},{b}", 10.0) if isinstance(theta_max, dict) else 10.0
        if p == "cartpole" and b == "mujoco" and word != "confirmed" and trained_at < 10.0:
            detail = (f"trained at θ0 ≤ {trained_at:g}°, not the paper's 10° (there the episodes reach the nonlinear "
                      "regime and the pole is lost, docs/method.md §6)" + (f"; {detail}" if detail else ""))
        elif p == "cartpole" and b == "mujoco" and word != "confirmed":
            extra = []
            gt = [r for r in t.get("gap_training", []) if r["backend"] == "mujoco" and is_ok(r["status"])]
            if gt:
                extra.append(f"trained at θ0 ≤ {fmt_range([r['theta0_max_deg'] for r in gt])}° (gap study) it converges")
            an = [r for r in t.get("anneal", []) if r["backend"] == "mujoco"]
            if an:
                last = {}
                for r in an:
                    if r["seed"] not in last or r["k"] > last[r["seed"]]["k"]:
                        last[r["seed"]] = r
                n_ok = sum(is_ok(r["status"]) for r in last.values())
                extra.append(f"by discount annealing in the small-signal regime {n_ok}/{len(last)} seeds converge")
            detail = ("finding: at the paper's θ0 ≤ 10° the episodes reach the nonlinear regime and the pole is lost"
                      + (f" ({detail})" if detail else "")
                      + ("; " + "; ".join(extra) if extra else ""))
            word = "not reproduced"
        # What the verdict rests on: the seeds, and every setting of these runs that is not the paper's.
        basis = [f"on {plural(len(runs), 'seed')}"]
        dep = ((manifest or {}).get("departures") or {}).get(f"{p},{b}") or {}
        if isinstance(dep, dict) and dep:
            basis.append("settings other than the paper's: " + ", ".join(f"{k} {fmt_setting(v)}" for k, v in sorted(dep.items())))
        detail = (detail + "; " if detail else "") + "; ".join(basis)
        out.append((f"Algorithm 1 converges to the optimal policy ({TITLE.get(p, p)}, {b})", measured, word, detail))
    return out


def fmt_setting(v):
    """A config value as a claim row names it: numbers as %g, a W0 matrix as its shape."""
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, (int, float)):
        return f"{v:g}"
    if isinstance(v, list):
        return f"a {len(v)}x{len(v[0]) if v and isinstance(v[0], list) else 1} matrix"
    return f'"{v}"' if isinstance(v, str) else json.dumps(v)


def claims_threshold(thr):
    at_p = [r for r in thr if r["T_minus_p"] == 0]
    below = [r for r in thr if r["T_minus_p"] == -1]
    ok_p = sum(is_ok(r["status"]) for r in at_p)
    fail_b = [r for r in below if not is_ok(r["status"])]
    ns = sorted({r["n"] for r in thr})
    formula = all(r["p"] == (4 + 2 * r["n"]) * (5 + 2 * r["n"]) // 2 for r in thr)
    ptxt = "p = (4+2n)(5+2n)/2" if formula else "p (the number of features)"
    measured = (f"for n = {', '.join(map(str, ns))}: T = {ptxt} converged in {ok_p}/{len(at_p)} cases; "
                f"T = p − 1 failed in {len(fail_b)}/{len(below)}" +
                (f" ({fmt_failures([r['status'] for r in fail_b])})" if fail_b else ""))
    if at_p and below and ok_p == len(at_p) and len(fail_b) == len(below):
        return [("Episode length T scales as a second-order polynomial of n", measured, "confirmed",
                 "the threshold is exactly T = p" + (" ≈ 2n², quadratic in n" if formula else ""))]
    return [("Episode length T scales as a second-order polynomial of n", measured, "partly",
             f"{plural(len(at_p) - ok_p, 'run')} at T = p failed, {len(below) - len(fail_b)} at T = p − 1 converged")]


def claims_episode_length(el):
    out = []
    for b in backends_of(el):
        for p in PLANTS:
            rows = [r for r in el if r["plant"] == p and r["backend"] == b]
            if not rows:
                continue
            below = [r for r in rows if r["T_over_p"] < 1]
            above = [r for r in rows if r["T_over_p"] >= 1]
            ok_a, bad_a = split_ok(above)
            ok_b, bad_b = split_ok(below)
            measured = (f"T < p: {len(bad_b)}/{len(below)} runs fail" +
                        (f" ({fmt_failures([r['status'] for r in bad_b])})" if bad_b else "") +
                        f"; T ≥ p: {len(ok_a)}/{len(above)} converge" +
                        (f", final error {fmt_range([r['W_rel_err'] for r in ok_a], '.1e')} over those" if ok_a else "") +
                        (f"; {fmt_failures([r['status'] for r in bad_a])} at T ≥ p (excluded)" if bad_a else ""))
            if len(bad_b) == len(below) and len(ok_a) == len(above):
                word, detail = "confirmed", "a sharp threshold at T = p, no gradual trend above it"
            elif ok_a:
                word = "partly"
                detail = (f"{plural(len(bad_a), 'run')} with T ≥ p failed ({fmt_failures([r['status'] for r in bad_a])})"
                          if bad_a else "") + ("; " if bad_a and ok_b else "") + \
                         (f"{plural(len(ok_b), 'run')} with T < p converged" if ok_b else "")
            else:
                word, detail = "not reproduced", "no run converged at T ≥ p"
            out.append((f"Quality of the learned policy vs episode length ({TITLE[p]}, {b})", measured, word, detail))
    return out


def claims_discount(disc):
    out = []
    for b in backends_of(disc):
        for p in PLANTS:
            rows = sorted((r["gamma"], r) for r in disc if r["plant"] == p and r["backend"] == b)
            if not rows:
                continue
            gs = [g for g, _ in rows]
            fails = [g for g, r in rows if not r["W_star_task_success"]]
            succ = [g for g in gs if g not in fails]
            if not fails:
                measured = f"W*_γ does the task for every γ tested ({fmt_range(gs)})"
                word, detail = "not reproduced", "the task check shows no myopia; see the running costs in fig_discount"
            else:
                measured = (f"W*_γ fails the task for γ ∈ {{{', '.join(f'{g:g}' for g in fails)}}}, does it for "
                            + (f"γ ∈ {{{', '.join(f'{g:g}' for g in succ)}}}" if succ else "no γ"))
                if succ and max(fails) < min(succ):
                    word, detail = "confirmed", f"the task fails for every γ ≤ {max(fails):g} and succeeds for every γ ≥ {min(succ):g}"
                else:
                    word, detail = "partly", "the failures are not confined to the smallest γ"
            out.append((f"Smaller γ makes the policy myopic ({TITLE[p]}, {b})", measured, word, detail))
    return out


def claims_exploration(ex, nrows, nw):
    out = []
    for b in backends_of(ex):
        for p in PLANTS:
            rows = [r for r in ex if r["plant"] == p and r["backend"] == b]
            if not rows:
                continue
            by = defaultdict(list)
            for r in rows:
                by[r["sigma2"]].append(r)
            parts = []
            for s2, rs in sorted(by.items()):
                ok, bad = split_ok(rs)
                parts.append(f"σ² = {s2:g}: {fmt_range([r['W_rel_err'] for r in ok], '.0e')}" +
                             (f" ({fmt_failures([r['status'] for r in bad])})" if bad else ""))
            allok = [r for r in rows if is_ok(r["status"])]
            bad = [r for r in rows if not is_ok(r["status"])]
            measured = ("final ‖W−W*‖/‖W*‖ over the converged seeds (each its own problem): " + "; ".join(parts))
            claim = f"Exploration σ² sets the spread of the policies tried ({TITLE[p]}, {b})"
            noise = [r for r in nrows if r["plant"] == p and r["backend"] == b]
            if noise:
                sp = _noise_spread(nrows, nw, p, b)
                xs = sorted(sp)
                vals = [(x, sp[x][3]) for x in xs if finite(sp[x][3])]
                nseeds = len(sp[xs[0]][1]) + len(sp[xs[0]][2])
                nbad = sum(len(v[2]) for v in sp.values())
                measured2 = (f"one problem, {nseeds} noise seeds: spread max_ij std(W_ij)/max|W*| = " +
                             "; ".join(f"σ² = {x:g}: {v:.1e}" for x, v in vals) +
                             (f" ({plural(nbad, 'failed run')} excluded)" if nbad else ""))
                grows = len(vals) >= 2 and all(b2 >= a2 for (_, a2), (_, b2) in zip(vals, vals[1:])) and \
                    vals[-1][1] > 10 * max(vals[0][1], 1e-300)
                word = "confirmed" if grows else "not reproduced"
                detail = (f"the spread grows with σ² from {vals[0][1]:.1e} to {vals[-1][1]:.1e}" if grows else
                          "the spread of the learned W over noise seeds does not grow with σ²") if vals else ""
                if not vals:
                    word, detail = "not measured", "no converged run in the one-problem data"
                out.append((claim, measured2, word, detail))
                continue
            worst = max((r["W_rel_err"] for r in allok), default=float("nan"))
            with_ok = sorted({r["sigma2"] for r in allok})
            without = [s2 for s2 in sorted(by) if s2 not in with_ok]
            detail = ("this experiment keeps only the final W, and the seeds draw different problems (b), so the spread "
                      "of policies over noise draws on one problem is not measured")
            if len(with_ok) >= 2:
                detail += (f"; where a seed converged the final W equals W* to ≤ {worst:.0e} "
                           f"({'every σ²' if not without else 'σ² ∈ {' + ', '.join(f'{x:g}' for x in with_ok) + '}'}), "
                           "so σ² changes the regression's conditioning, not the policy learned")
            elif with_ok:
                detail += (f"; seeds converged only at σ² = {with_ok[0]:g} (final W within {worst:.0e} of W*), too few "
                           "to compare σ²")
            if without:
                detail += f"; no seed converged at σ² ∈ {{{', '.join(f'{x:g}' for x in without)}}}"
            if bad:
                detail += f" ({plural(len(bad), 'failed run')} excluded)"
            out.append((claim, measured, "not measured", detail))
    return out


def robustness_counts(rows):
    cells = defaultdict(lambda: [0, 0, 0])
    for r in rows:
        key = (r["plant"], r["backend"], r["timing"], r["percent"])
        cells[key][0] += r["task_success"]
        cells[key][1] += 1
        cells[key][2] += r["dare_task_success"]
    return cells


def claims_robustness(cells):
    out = []
    for b in sorted({k[1] for k in cells}, key=lambda b: (b != "linear", b)):
        pm80 = [cells[k] for k in cells if k[0] == "pointmass" and k[1] == b and k[3] == 80]
        if pm80:
            s, n, f = sum(c[0] for c in pm80), sum(c[1] for c in pm80), sum(c[2] for c in pm80)
            word = "confirmed" if s == n else ("mostly" if s >= 0.8 * n else "not reproduced")
            out.append((f"Point mass tolerates lesions of up to 80 % ({b})",
                        f"80 % lesioned: {s}/{n} successes over all timings (the lesioned plant's own optimum: {f}/{n})",
                        word, "" if s == n else f"{n - s} of {n} runs failed the task"))
        cp = [(k, c) for k, c in cells.items() if k[0] == "cartpole" and k[1] == b]
        big = [c for k, c in cp if k[3] >= 20]
        if big:
            s, n, feas = sum(c[0] for c in big), sum(c[1] for c in big), sum(c[2] for c in big)
            if s >= n:
                word, detail = "confirmed", ""
            elif s >= 0.5 * n:
                word, detail = "partly", f"{n - s} of {n} runs did not recover"
            else:
                word, detail = "not reproduced", ("for lesions ≥ 20 %: the policy in use destabilises the lesioned plant "
                                                  "and Algorithm 1 cannot recover through an inadmissible policy")
            out.append((f"Cart-pole network recovers from lesions ({b})",
                        f"lesions ≥ 20 %: {s}/{n} recovered, although the lesioned plant's own optimum does the task in "
                        f"{feas}/{n}", word, detail))
    return out


def claims_gap(gap, gtrain):
    basins, grid_end = gap_basins(gap)
    lin = [basins[k] for k in basins if k[1] == "linear"]
    muj = [basins[k] for k in basins if k[1] == "mujoco"]

    def rng(bs):
        vals = [b[0] for b in bs]
        if any(v is None for v in vals):
            n_none = sum(v is None for v in vals)
            rest = [b for b in bs if b[0] is not None]
            return (rng(rest) + "; " if rest else "") + f"{plural(n_none, 'controller')} with no basin"
        cap = grid_end if any(b[1] for b in bs) else None
        return fmt_censored_range(vals, cap, "g", "°")

    small = [r for r in gtrain.values() if r["backend"] == "mujoco" and is_ok(r["status"])]
    failed_tr = [r for r in gtrain.values() if not is_ok(r["status"])]
    small_txt = "; ".join(f"trained on MuJoCo with θ0 ≤ {r['theta0_max_deg']:g}°: converged, "
                          f"‖W−W*_MuJoCo‖/‖W*_MuJoCo‖ = {r['W_rel_err']:.1e}" for r in small)
    fail_txt = "; ".join(f"training at θ0 ≤ {r['theta0_max_deg']:g}° ({r['backend']}) {status_word(r['status'])}"
                         for r in failed_tr)
    measured = (f"basin of every controller (θ0 grid up to {grid_end:g}°): {rng(lin)} on the linear model, "
                f"{rng(muj)} on MuJoCo" + (f"; {small_txt}" if small_txt else "") + (f"; {fail_txt}" if fail_txt else ""))
    mv = [b[0] for b in muj if b[0] is not None]
    if mv and not all(b[1] for b in muj):
        detail = f"the linear theory holds on the real pendulum only for |θ0| ≲ {max(mv):g}°"
        word = "finding"
    elif mv:
        detail, word = "every controller balances every start of the grid on MuJoCo", "confirmed"
    else:
        detail, word = "no controller balances on MuJoCo", "not reproduced"
    return [("(linear plants only) the learned controller balances the cart-pole", measured, word, detail)]


# ---- the report --------------------------------------------------------------------------------

def build(d, manifest, t, figs_items):
    doc = Doc(str(manifest.get("title", "epinet reproduce report")))
    claims = []
    if t.get("convergence"):
        claims += claims_convergence(t["convergence"], t, manifest)
    if t.get("threshold"):
        claims += claims_threshold(t["threshold"])
    if t.get("episode_length"):
        claims += claims_episode_length(t["episode_length"])
    if t.get("discount"):
        claims += claims_discount(t["discount"])
    if t.get("exploration"):
        claims += claims_exploration(t["exploration"], t.get("exploration_noise", []), t.get("exploration_noise_w", []))
    rob = t.get("robustness", [])
    cells = robustness_counts(rob) if rob else {}
    if cells:
        claims += claims_robustness(cells)
    gap = t.get("gap", [])
    gtrain = {r["controller"]: r for r in t.get("gap_training", [])}
    if gap:
        claims += claims_gap(gap, gtrain)

    doc.heading(2, "Settings")
    doc.para(f"{'Quick' if manifest.get('quick') else 'Full'} run, backends {', '.join(manifest.get('backends', []))}, "
             f"{manifest.get('runs_total')} runs. Every number below is computed from the CSVs in this directory.")
    doc.meta(meta_rows(manifest))
    doc.heading(2, "How to read this report")
    doc.bullets([
        "A run whose status is not “converged” (fell, diverged, hit max_iter, rank-deficient) is a failed run. Its W is "
        "the last iterate, not a learned optimum: figures draw it grey and dashed with × markers, hollow, or leave it "
        "out and say so; ranges of results exclude it and give the count of the runs they exclude.",
        "A value that stopped at the end of its grid is a lower bound and is written “≥ x” (a basin that reaches the "
        "last θ0 tried); ▲ at the top of a log axis marks a value off the scale (J = ∞).",
        "Trajectory panels re-apply the task check of docs/method.md §3–§4 (point mass within 5 % of the target; cart-pole "
        "|θ| ≤ 10° throughout, |θ_T| ≤ 0.5°) and label a trajectory that fails it.",
    ])
    doc.heading(2, "Claims")
    doc.claims(claims)
    if rob:
        doc.heading(2, "Robustness table")
        pcts = sorted({k[3] for k in cells})
        groups = sorted({k[:3] for k in cells}, key=lambda g: (PLANTS.index(g[0]), g[1] != "linear", TIMINGS.index(g[2])))
        rows, italic = [], []
        for g in groups:
            rows.append([TITLE[g[0]], g[1], g[2]] + [f"{cells[g + (p,)][0]}/{cells[g + (p,)][1]}" if g + (p,) in cells
                                                     else "–" for p in pcts])
            if g == [x for x in groups if x[:2] == g[:2]][-1]:
                italic.append(len(rows))
                rows.append([TITLE[g[0]], g[1], "DARE optimum of the lesioned plant"] +
                            [f"{cells[g + (p,)][2]}/{cells[g + (p,)][1]}" if g + (p,) in cells else "–" for p in pcts])
        doc.table(["plant", "backend", "lesion at"] + [f"{p} %" for p in pcts], rows, italic,
                  caption="Successes of the final policy (task check on the lesioned plant) over seeds × random unit "
                          "subsets; the italic rows are the feasibility reference: the DARE optimum of the lesioned plant.")
    if gap:
        basins, grid_end = gap_basins(gap)
        doc.heading(2, "The nonlinear gap (MuJoCo cart-pole)")
        doc.table(["controller", "linear model", "MuJoCo"],
                  [[gap_name(c), fmt_basin(basins.get((c, "linear"), (None, False)), grid_end),
                    fmt_basin(basins.get((c, "mujoco"), (None, False)), grid_end)]
                   for c in sorted({k[0] for k in basins})],
                  caption=f"Basin of attraction: the largest initial angle θ0 of the grid (0–{grid_end:g}°) up to which "
                          "every start balances (|θ_T| ≤ 0.5°, never past the fall angle); “≥” where every start of "
                          "the grid balances, so the true basin is larger.")
        ol = t.get("gap_openloop", [])
        if ol:
            rows = []
            for r in sorted(ol, key=lambda r: r["theta0_deg"]):
                m_, l_, e_ = r["mujoco_deg"], r["linearised_deg"], r["euler_deg"]
                rows.append([f"{r['theta0_deg']:g}°", f"{m_:.2f}", f"{l_:.2f} ({l_ - m_:+.2f})", f"{e_:.2f} ({e_ - m_:+.2f})"])
            doc.table(["θ0", "MuJoCo", "exact linearisation (error)", "paper's Euler model (error)"], rows,
                      caption="Open loop at zero force, θ after 0.5 s (degrees): MuJoCo against its own exact "
                              "linearisation and against the paper's Euler model.")
        if gtrain:
            rows = [[c, r["backend"], f"{r['theta0_max_deg']:g}°", r["status"] or "–", str(r["iterations"]),
                     fmt_num(r["W_rel_err"]) if is_ok(r["status"]) else f"– (failed run; last iterate {fmt_num(r['W_rel_err'])})",
                     fmt_num(r["W_rel_err_paper"]) if is_ok(r["status"]) else "–",
                     "success" if r["task_success"] else "failed"] for c, r in sorted(gtrain.items())]
            doc.table(["controller", "backend", "θmax", "status", "episodes", "‖W−W*‖/‖W*‖", "vs paper's W*", "task"], rows,
                      caption="Training runs of the study (the MuJoCo ones learn at θ0 ~ U(−θmax, θmax)); a failed run has "
                              "no result, only the error of its last iterate.")
    roa = roa_lib.from_tables(t) if roa_lib.has_roa(t) else None
    if roa is not None or t.get("curriculum"):
        roa_lib.section(doc, roa, t.get("curriculum", []))
    rec, smp, ann = t.get("recovery", []), t.get("samples", []), t.get("anneal", [])
    if rec or smp or ann:
        doc.heading(2, "Beyond the paper")
    if rec:
        rc = robustness_counts(rec)
        rows = []
        for k in sorted(rc, key=lambda k: (k[1] != "linear", TIMINGS.index(k[2]), k[3])):
            plain_ = cells.get(k, None)
            rows.append([k[1], k[2], f"{k[3]} %", f"{rc[k][0]}/{rc[k][1]}",
                         f"{plain_[0]}/{plain_[1]}" if plain_ else "–", f"{rc[k][2]}/{rc[k][1]}"])
        doc.table(["backend", "lesion at", "percent", "with recovery", "Algorithm 1", "DARE optimum feasible"], rows,
                  caption=["Cart-pole lesions with recovery (", code('"recover": true'),
                           ": an inadmissible policy detected from data is learned through by discount annealing) "
                           "against plain Algorithm 1 (the robustness table above). On MuJoCo, recovery runs in the "
                           "small-signal regime (θ0 ≤ 0.01°, σ² = 1e-6, the MuJoCo defaults of ", code("recover"),
                           "), Algorithm 1 at the paper's settings."])
    if smp:
        runs = defaultdict(list)
        for r in smp:
            runs[(r["plant"], r["backend"], r["strategy"], r["seed"])].append((r["samples"], r["W_rel_err"]))
        reach = defaultdict(list)
        for thr_ in (1e-8, 1e-2):
            for key, pts in sorted(runs.items()):
                hit = [q[0] for q in sorted(pts) if finite(q[1]) and q[1] <= thr_]
                reach[key[:3] + (thr_,)].append(hit[0] if hit else None)

        def fmt_reach(v):
            n_hit = sum(x is not None for x in v)
            return ", ".join("–" if x is None else str(x) for x in v) + (f" ({n_hit}/{len(v)} reached)" if v else "")

        rows = []
        for (p_, b_) in sorted({k[:2] for k in reach}, key=lambda k: (PLANTS.index(k[0]), k[1] != "linear")):
            rows.append([TITLE[p_], b_] + [fmt_reach(reach.get((p_, b_, st, thr_), [])) for thr_ in (1e-8, 1e-2)
                                            for st in ("paper", "reuse")])
        doc.table(["plant", "backend", "Algorithm 1, 1e-8", "sample reuse, 1e-8", "Algorithm 1, 1e-2", "sample reuse, 1e-2"],
                  rows, caption="Environment steps to reach ‖W−W*‖/‖W*‖ ≤ 1e-8 and ≤ 1e-2 (per seed; – = not reached; "
                                "on the MuJoCo cart-pole, trained at θ0 ≤ 2°, the regression is not exact and the stop "
                                "rule is ‖ΔH‖ ≤ 1e-3).")
    if ann:
        runs_a = defaultdict(list)
        for r in ann:
            runs_a[(r["backend"], r["seed"])].append(r)
        rows = []
        for (b_, sd), rs in sorted(runs_a.items()):
            rs.sort(key=lambda r: r["k"])
            last = rs[-1]
            ok = is_ok(last["status"])
            rows.append([b_, str(sd), last["status"], str(len({r["gamma"] for r in rs})), str(last["samples"]),
                         fmt_num(last["W_rel_err"]) if ok else f"– (failed run; last iterate {fmt_num(last['W_rel_err'])})",
                         "success" if last["task_success"] else "failed"])
        doc.table(["backend", "seed", "status", "γ stages", "environment steps", "final ‖W−W*‖/‖W*‖", "task"], rows,
                  caption=["Cart-pole from W0 = 0 by discount annealing (", code('"W0": "zero", "strategy": "anneal"'), ")."])
    vdir = os.path.join(d, "videos")
    videos = sorted(f for f in os.listdir(vdir) if f.endswith(".mp4")) if os.path.isdir(vdir) else []
    if videos:
        doc.heading(2, "Videos")
        doc.para(["Rendered on MuJoCo (", code("--video"), ", as ", code("epinet render"),
                  ") with policies learned on the linear model:"])
        doc.bullets([[link(f"videos/{v}", f"videos/{v}")] for v in videos])
    if figs_items:
        doc.heading(2, "Figures")
        for name, caption, alt in figs_items:
            doc.figure(name, caption, alt, d, FIG_TITLES.get(name, name))
    return doc, claims


FIG_TITLES = {
    "fig_convergence": "convergence per seed",
    "fig_heatmaps": "W* and the learned W",
    "fig_activity": "network activity and elements of W_k",
    "fig_trajectories": "trajectories of the learned and optimal policies",
    "fig_episode_length": "episode length and the threshold T = p",
    "fig_discount": "running cost of W*_γ",
    "fig_exploration": "exploration σ²",
    "fig_lesions": "lesions before, during and after learning",
    "fig_gap": "the nonlinear gap",
    "fig_roa": "regions of attraction",
    "fig_curriculum": "the curriculum on MuJoCo",
    "fig_samples": "environment steps against accuracy",
}


def meta_rows(manifest):
    def get(k):
        v = manifest.get(k)
        return "unknown" if v in (None, "") else str(v)
    rows = [("version", get("version")), ("git commit", get("git_commit")),
            ("run", "quick" if manifest.get("quick") else "full"),
            ("backends", ", ".join(manifest.get("backends", [])) or "unknown"),
            ("experiments", ", ".join(manifest.get("experiments", [])) or "unknown"),
            ("runs", f"{manifest.get('runs_in_shard', manifest.get('runs_total'))} of {manifest.get('runs_total')}"),
            ("shard", f"{manifest.get('shard_index', 0) + 1} of {manifest.get('shard_count', 1)}"
             if not manifest.get("merged_from") else f"merged from {len(manifest['merged_from'])} shards")]
    if "wall_s" in manifest:
        # wall_s is the time of the runs alone, measured before the report (and, in the demo,
        # before the videos) is made: labelled as what it is, not as the command's wall time.
        if manifest.get("command") == "demo":
            label = "learning time (the runs; the report and videos take the rest of the demo)"
        elif manifest.get("runs_resumed"):
            label = f"compute time of this invocation ({manifest['runs_resumed']} runs taken from the journal)"
        else:
            label = "compute time of the runs (before the report)"
        rows.append((label, f"{float(manifest['wall_s']):.1f} s"))
    if "mujoco_warnings" in manifest:
        rows.append(("MuJoCo warnings", str(manifest["mujoco_warnings"])))
    return rows


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def make_figures(plt, d, t):
    F = Figures(plt, d)
    conv = t.get("convergence", [])
    if conv:
        fig_convergence(F, conv)
    if t.get("heatmap"):
        fig_heatmaps(F, t["heatmap"], conv)
    if t.get("activity") or t.get("w_elements"):
        fig_activity(F, t.get("activity", []), t.get("w_elements", []), conv)
    if t.get("trajectories"):
        fig_trajectories(F, t["trajectories"], conv)
    if t.get("episode_length") or t.get("threshold"):
        fig_episode_length(F, t.get("episode_length", []), t.get("threshold", []))
    if t.get("discount_cost"):
        fig_discount(F, t["discount_cost"], t.get("discount", []))
    if t.get("exploration"):
        fig_exploration(F, t["exploration"], t.get("exploration_w", []), t.get("exploration_noise", []),
                        t.get("exploration_noise_w", []))
    if t.get("lesion_timing"):
        fig_lesions(F, t["lesion_timing"], t.get("lesion_trajectories", []), t.get("lesion_runs", []))
    if t.get("gap"):
        fig_gap(F, t["gap"], t.get("gap_trajectories", []))
    roa = roa_lib.from_tables(t) if roa_lib.has_roa(t) else None
    if roa is not None:
        roa_lib.fig_roa(F, roa)
    if t.get("curriculum"):
        roa_lib.fig_curriculum(F, t["curriculum"], roa)
    if t.get("samples"):
        runs = defaultdict(list)
        for r in t["samples"]:
            runs[(r["plant"], r["backend"], r["strategy"], r["seed"])].append((r["samples"], r["W_rel_err"]))
        fig_samples(F, runs)
    return F.items


def run(d):
    manifest, t = load(d)
    plt = style()
    items = []
    if plt is None:
        print("report.py: warning: matplotlib is not installed (apt-get install python3-matplotlib): "
              "writing report.md and report.html without figures", file=sys.stderr)
    else:
        items = make_figures(plt, d, t)
    doc, _ = build(d, manifest, t, items)
    write_atomic(os.path.join(d, "report.md"), doc.markdown())
    write_atomic(os.path.join(d, "report.html"), doc.html())


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: report.py DIR", file=sys.stderr)
        return 2
    try:
        run(argv[0])
    except ReportError as e:
        print(f"report.py: error: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # any other failure is still one line naming what went wrong
        if os.environ.get("EPINET_REPORT_DEBUG"):
            raise
        print(f"report.py: error: {type(e).__name__}: {e} (while reporting on {argv[0]})".replace("\n", " "),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
