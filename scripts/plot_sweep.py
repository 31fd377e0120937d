#!/usr/bin/python3
"""A figure per axis of an `epinet sweep` (or of its merged shards) from the CSVs it wrote:
runs.csv, timing.csv and manifest.json (docs/sweeps.md).

Usage: /usr/bin/python3 scripts/plot_sweep.py DIR
Writes DIR/sweep_AXIS.png and .svg for every axis, and DIR/fits.csv: the growth exponent of the
median seconds per iteration, regression bytes and peak RSS against every numeric axis (a
least-squares line through log(median) against log(axis value), over the points where every
run converged). Exit 1 with a one-line message naming the file for a missing, empty or
malformed CSV; without matplotlib a warning and no figures (fits.csv is still written).

Failed runs (status other than converged) are never drawn as data: each panel's values are over
the converged runs only (median, with the min–max range as a bar), and the first panel counts
the converged and the failed runs per axis value.
"""
import json
import math
import os
import re
import statistics
import sys
from collections import OrderedDict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from report_lib import FAIL_COLOR, ReportError, is_ok, read_csv, save_figure, style, table_schema  # noqa: E402


def number(s):
    try:
        v = float(s)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def load(d):
    path = os.path.join(d, "manifest.json")
    try:
        with open(path, encoding="utf-8") as f:
            manifest = json.load(f)
    except (OSError, ValueError) as e:
        raise ReportError(f"{path}: cannot be read ({e})") from None
    if not isinstance(manifest, dict) or manifest.get("kind") != "sweep" or not isinstance(manifest.get("columns"), list):
        raise ReportError(f"{path}: not the manifest of an epinet sweep")
    runs = read_csv(os.path.join(d, "runs.csv"), table_schema(manifest, path, "runs"))
    timing = {r["run"]: r for r in read_csv(os.path.join(d, "timing.csv"), table_schema(manifest, path, "timing"))}
    for r in runs:
        t = timing.get(r["run"])
        if t is None:
            raise ReportError(f"{os.path.join(d, 'timing.csv')}: no row for run {r['run']}")
        r.update({k: t[k] for k in ("wall_s", "learn_s", "s_per_iteration", "peak_rss_kb")})
    return manifest, runs


def fit_exponent(xs, ys):
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x and y and x > 0 and y > 0]
    if len(pts) < 3:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    if sxx == 0:
        return None
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx


QUANTITIES = [
    ("iterations", "iterations to the stop rule", False),
    ("W_rel_err", "‖W−W*‖/‖W*‖", True),
    ("s_per_iteration", "seconds per iteration", True),
    ("memory", "memory (MB)", True),
]


def by_value(rows, axis):
    groups = OrderedDict()
    for r in rows:
        groups.setdefault(r[axis], []).append(r)
    return groups


def series_of(rows, axis, others):
    """One series per combination of the other axes' values (at most 6; more are pooled)."""
    keyed = OrderedDict()
    for r in rows:
        keyed.setdefault(tuple(r[o] for o in others), []).append(r)
    if len(keyed) > 6:
        return [("all values of " + ", ".join(others), rows)]
    return [(", ".join(f"{o}={v}" for o, v in zip(others, k)) if others else "", rs) for k, rs in keyed.items()]


def fits(runs, columns):
    out = []
    for axis in columns:
        if not all(number(r[axis]) is not None for r in runs):
            continue
        others = [c for c in columns if c != axis]
        for label, rows in series_of(runs, axis, others):
            groups = by_value(rows, axis)
            xs, t, b, rss = [], [], [], []
            for v, rs in groups.items():
                ok = [r for r in rs if is_ok(r["status"])]
                if not ok or len(ok) != len(rs):
                    continue
                xs.append(number(v))
                t.append(statistics.median(r["s_per_iteration"] for r in ok))
                b.append(statistics.median(r["regression_bytes"] for r in ok))
                m = [r["peak_rss_kb"] for r in ok if math.isfinite(r["peak_rss_kb"])]
                rss.append(statistics.median(m) if len(m) == len(ok) else None)
            for name, ys in (("s_per_iteration", t), ("regression_bytes", b), ("peak_rss_kb", rss)):
                e = fit_exponent(xs, ys)
                if e is not None:
                    out.append((axis, label, name, e, len(xs), min(xs), max(xs)))
            # The peak RSS above that of the smallest point (the program's own baseline), which
            # is what grows with the problem; the smallest point itself is left out.
            if rss and all(v is not None for v in rss) and len(xs) > 3:
                i0 = xs.index(min(xs))
                pts = [(x, v - rss[i0]) for i, (x, v) in enumerate(zip(xs, rss)) if i != i0]
                e = fit_exponent([p[0] for p in pts], [p[1] for p in pts])
                if e is not None:
                    out.append((axis, label, "peak_rss_above_smallest_kb", e, len(pts), min(p[0] for p in pts),
                                max(p[0] for p in pts)))
    return out


def plot_axis(plt, d, axis, runs, columns):
    numeric = all(number(r[axis]) is not None for r in runs)
    values = list(OrderedDict.fromkeys(r[axis] for r in runs))
    pos = {v: (number(v) if numeric else i) for i, v in enumerate(values)}
    others = [c for c in columns if c != axis]
    fig, axs = plt.subplots(1, 5, figsize=(22, 4.4))
    series = series_of(runs, axis, others)
    n_ok = sum(is_ok(r["status"]) for r in runs)
    fig.suptitle(f"epinet sweep over {axis}: {n_ok}/{len(runs)} runs converged; values over converged runs "
                 f"(median, bar = min–max); failed runs counted, never plotted as data")
    width = 0.8 / max(1, len(series))
    exps = {(lab, q): e for a, lab, q, e, *_ in fits(runs, columns) if a == axis}
    fit_text = {2: [], 3: []}
    for si, (label, rows) in enumerate(series):
        color = f"C{si % 10}"
        groups = by_value(rows, axis)
        xs = [pos[v] for v in groups]
        ok_counts = [sum(is_ok(r["status"]) for r in rs) for rs in groups.values()]
        bad_counts = [len(rs) - k for rs, k in zip(groups.values(), ok_counts)]
        ax = axs[0]
        if numeric:
            ax.plot(xs, ok_counts, "o-", color=color, ms=4, label=label or "converged")
            if any(bad_counts):
                ax.plot(xs, bad_counts, "x--", color=FAIL_COLOR, ms=6, label="failed" if si == 0 else None)
        else:
            off = [x - 0.4 + width * (si + 0.5) for x in xs]
            ax.bar(off, ok_counts, width=width, color=color, label=label or "converged")
            ax.bar(off, bad_counts, width=width, bottom=ok_counts, color=FAIL_COLOR, hatch="xx",
                   label="failed" if si == 0 else None)
        for qi, (q, _, _) in enumerate(QUANTITIES, start=1):
            ax = axs[qi]
            mx, med, lo, hi, kinds = [], [], [], [], []
            for v, rs in groups.items():
                ok = [r for r in rs if is_ok(r["status"])]
                if not ok:
                    continue
                if q == "memory":
                    measured = [r["peak_rss_kb"] / 1024 for r in ok if math.isfinite(r["peak_rss_kb"])]
                    vals = measured if len(measured) == len(ok) else [r["regression_bytes"] / 1e6 for r in ok]
                    kinds.append(len(measured) == len(ok))
                else:
                    vals = [r[q] for r in ok if math.isfinite(r[q])]
                if not vals:
                    continue
                mx.append(pos[v])
                m = statistics.median(vals)
                med.append(m)
                lo.append(m - min(vals))
                hi.append(max(vals) - m)
            # Points with failed runs: a grey × on the axis's floor (counted, not a value).
            fx = [pos[v] for v, rs in groups.items() if any(not is_ok(r["status"]) for r in rs)]
            if fx:
                ax.plot(fx, [0.02] * len(fx), "x", color=FAIL_COLOR, ms=7, mew=1.5, ls="none",
                        transform=ax.get_xaxis_transform(), clip_on=False,
                        label="has failed runs" if si == 0 else None)
            if mx:
                ax.errorbar(mx, med, yerr=[lo, hi], fmt="o-" if numeric else "o", color=color, ms=4, capsize=3,
                            label=label or None)
            want = {"s_per_iteration": ["s_per_iteration"], "memory": ["peak_rss_above_smallest_kb", "regression_bytes"]}
            for fq in want.get(q, []):
                if (label, fq) in exps:
                    what = "above the smallest n's" if fq.startswith("peak") else ""
                    fit_text[qi - 1].append((color, f"{label + ': ' if label else ''}∝ {axis}^{exps[(label, fq)]:.2f} {what}"))
                    break
            if q == "memory" and mx and si == 0:
                ax.set_title("peak RSS per run (MB, --isolate)" if all(kinds) else
                             "regression estimate 8(2Tp+4p²) (MB)")
    for k, lines in fit_text.items():
        for li, (color, text) in enumerate(lines):
            axs[k + 1].text(0.03, 0.95 - 0.08 * li, "fit: " + text, transform=axs[k + 1].transAxes, va="top",
                            fontsize=9, color=color)
    titles = ["runs converged (× failed)"] + [t for _, t, _ in QUANTITIES]
    for i, ax in enumerate(axs):
        if i != 4 or not ax.get_title():
            ax.set_title(titles[i])
        ax.set_xlabel(axis)
        if not numeric:
            ax.set_xticks(range(len(values)))
            ax.set_xticklabels(values, rotation=30, ha="right")
    for qi, (_, _, logy) in enumerate(QUANTITIES, start=1):
        if logy:
            axs[qi].set_yscale("log")
            if numeric and all(pos[v] > 0 for v in values) and len(values) > 2:
                axs[qi].set_xscale("log")
    if len(series) > 1 or series[0][0]:
        axs[0].legend(fontsize=8)
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", axis)
    save_figure(plt, fig, d, f"sweep_{safe}")


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def run(d):
    manifest, runs = load(d)
    columns = manifest["columns"]
    lines = ["axis,series,quantity,exponent,points,axis_min,axis_max"]
    for axis, label, name, e, n, lo, hi in fits(runs, columns):
        lines.append(f"{axis},{label.replace(',', ';')},{name},{e:.4g},{n},{lo:g},{hi:g}")
    write_atomic(os.path.join(d, "fits.csv"), "\n".join(lines) + "\n")
    plt = style()
    if plt is None:
        print("plot_sweep.py: warning: matplotlib is not installed (apt-get install python3-matplotlib): no figures",
              file=sys.stderr)
        return
    for axis in columns:
        plot_axis(plt, d, axis, runs, columns)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: plot_sweep.py DIR", file=sys.stderr)
        return 2
    try:
        run(argv[0])
    except ReportError as e:
        print(f"plot_sweep.py: error: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # any other failure is still one line naming what went wrong
        print(f"plot_sweep.py: error: {type(e).__name__}: {e} (while plotting {argv[0]})".replace("\n", " "),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
