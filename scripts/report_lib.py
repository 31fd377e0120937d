"""Shared pieces of report.py and plot_gap.py: strict CSV reading, the honesty helpers that
decide what counts as a result and how censored values are written, and the figure style.

Nothing here needs matplotlib except `style()`, `save_figure()` and the marker helpers, which
import it lazily.
"""
import csv
import json
import math
import os
import sys


class ReportError(Exception):
    """A problem with the input (a missing, empty or malformed CSV, a bad manifest): the
    message names the file and, where it can, the line and column."""


# ---- run statuses ----------------------------------------------------------------------------

OK_STATUS = "converged"
# Every status the learner writes other than "converged" is a failed run: its W is the last
# iterate, not a learned optimum, and is never a result.
FAILED_STATUSES = ("fell", "diverged", "max_iter", "rank_deficient")
STATUS_WORDS = {
    "fell": "fell",
    "diverged": "diverged",
    "max_iter": "hit max_iter",
    "rank_deficient": "rank-deficient",
    "unknown": "unknown status",
    "": "no status",
}


def is_ok(status):
    return status == OK_STATUS


def status_word(status):
    return STATUS_WORDS.get(status, status)


def split_ok(rows, key="status"):
    """(rows that converged, rows that did not)."""
    ok = [r for r in rows if is_ok(r[key])]
    bad = [r for r in rows if not is_ok(r[key])]
    return ok, bad


def status_counts(statuses):
    """{status: count} of the failed statuses, in a fixed order (known ones first)."""
    counts = {}
    for s in statuses:
        if not is_ok(s):
            counts[s] = counts.get(s, 0) + 1
    order = {s: i for i, s in enumerate(FAILED_STATUSES)}
    return dict(sorted(counts.items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0])))


def fmt_failures(statuses):
    """'1 fell, 2 hit max_iter' for the failed statuses among `statuses`; '' when none failed."""
    return ", ".join(f"{n} {status_word(s)}" for s, n in status_counts(statuses).items())


# ---- numbers ---------------------------------------------------------------------------------

def fmt_num(v, spec=".1e"):
    if v is None:
        return "–"
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, float) and math.isinf(v):
        return "∞" if v > 0 else "−∞"
    return format(v, spec)


def fmt_range(values, spec="g", unit="", sep="–"):
    """'a–b' over finite values, a single value when they are all equal ('6', never '6–6'),
    '–' when there are none. `unit` is appended once ('6–8°')."""
    vals = [v for v in values if v is not None and not (isinstance(v, float) and not math.isfinite(v))]
    if not vals:
        return "–"
    lo, hi = min(vals), max(vals)
    a, b = format(lo, spec), format(hi, spec)
    if a == b:
        return f"{a}{unit}"
    return f"{a}{sep}{b}{unit}"


def plural(n, word, words=None):
    return f"{n} {word if n == 1 else (words or word + 's')}"


def fmt_episodes(counts):
    """'6 episodes', '1 episode', '6–8 episodes'; '–' for none."""
    vals = sorted(set(counts))
    if not vals:
        return "–"
    r = fmt_range(vals, "d")
    return f"{r} episode" + ("" if vals == [1] else "s")


def fmt_censored(value, cap, spec="g", unit=""):
    """A value that stopped at the end of its grid is a lower bound: '≥ 60°', not '60°'."""
    if value is None:
        return "none"
    s = format(value, spec) + unit
    return f"≥ {s}" if cap is not None and value >= cap else s


def fmt_censored_range(values, cap, spec="g", unit=""):
    """A range of possibly censored values: '≥ 60°' when all hit the cap, '14.5° – ≥ 60°' when
    some do, '14.5–15.5°' when none do; 'none' for no values."""
    vals = [v for v in values if v is not None]
    if not vals:
        return "none"
    lo, hi = min(vals), max(vals)
    if cap is not None and lo >= cap:
        return f"≥ {format(cap, spec)}{unit}"
    if cap is not None and hi >= cap:
        return f"{format(lo, spec)}{unit} – ≥ {format(cap, spec)}{unit}"
    return fmt_range(vals, spec, unit)


def summarize_runs(statuses_values, what="‖W−W*‖/‖W*‖", spec=".1e", noun="seeds"):
    """One sentence on a set of runs given as (status, episodes, value): how many converged,
    in how many episodes, the range of `what` over the converged runs only, and the count of
    the failed ones, which are excluded from every range."""
    runs = list(statuses_values)
    ok = [r for r in runs if is_ok(r[0])]
    fails = fmt_failures([r[0] for r in runs])
    s = f"{len(ok)}/{len(runs)} {noun} converged"
    if ok:
        s += f" in {fmt_episodes([r[1] for r in ok])}; final {what} {fmt_range([r[2] for r in ok], spec)}"
    if fails:
        s += f"; {fails}" + (" (excluded from the ranges)" if ok else "")
    return s


def basin(points):
    """Largest θ0 up to which every start of the grid succeeds, from (θ0, success) pairs, and
    whether it is censored by the end of the grid. None when the first start already fails."""
    pts = sorted(points)
    if not pts:
        return None, False
    b = None
    for th, ok in pts:
        if not ok:
            return b, False
        b = th
    return b, True  # every start balanced: the true basin is at least the grid's end


# ---- input files ---------------------------------------------------------------------------

def read_json(path, missing):
    """The JSON value in `path`. Raises ReportError naming the file when it is missing (with the
    reason `missing`, e.g. "not an `epinet reproduce` output directory") or malformed."""
    if not os.path.exists(path):
        raise ReportError(f"{path}: missing ({missing})")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise ReportError(f"{path}: malformed ({e})".replace("\n", " ")) from None


def run_one_line(script, d, fn):
    """fn() for `script` on directory `d`, with its errors as one line on stderr: the
    ReportError's message, or any other exception's type and message (a traceback only under
    EPINET_REPORT_DEBUG). Returns the exit status: 0, or 1 after an error."""
    try:
        fn()
    except ReportError as e:
        print(f"{script}: error: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # one line naming the problem, never a traceback
        if os.environ.get("EPINET_REPORT_DEBUG"):
            raise
        print(f"{script}: error: {type(e).__name__}: {e} (while plotting {d})".replace("\n", " "), file=sys.stderr)
        return 1
    return 0


# ---- CSV reading -----------------------------------------------------------------------------

def _int(s):
    return int(s)


def _float(s):
    v = float(s)  # accepts nan, inf, -inf as the C++ writes them
    return v


def _flag(s):
    if s not in ("0", "1"):
        raise ValueError(f"expected 0 or 1, got {s!r}")
    return int(s)


# Column types: those a set's manifest.json records ("schema", studies/table_schema.h) and the
# one-letter forms of the scripts' own specs (i, f, b, s).
TYPES = {"int": _int, "real": _float, "flag": _flag, "text": str, "i": _int, "f": _float, "b": _flag, "s": str}


def parse_schema(spec):
    """'plant:text,seed:int,W_rel_err:real' (or 'plant,seed:i,W_rel_err:f') -> [(name, converter)].
    Raises KeyError for an unknown type."""
    cols = []
    for item in spec.split(","):
        name, _, t = item.partition(":")
        cols.append((name, TYPES[t or "s"]))
    return cols


def table_schema(manifest, mpath, name):
    """The columns of table `name` as its set's manifest records them ("schema": {TABLE:
    "run:int,plant:text,..."}): [(name, converter)]. Raises ReportError naming the manifest when
    there is none or it is malformed."""
    schema = manifest.get("schema")
    if not isinstance(schema, dict):
        raise ReportError(f"{mpath}: malformed (no key 'schema', the columns of its tables)")
    spec = schema.get(name)
    if not isinstance(spec, str) or not spec:
        raise ReportError(f"{mpath}: malformed (no schema for table {name!r})")
    try:
        return parse_schema(spec)
    except KeyError as e:
        raise ReportError(f"{mpath}: malformed schema of table {name!r} (unknown type {e.args[0]!r})") from None


def read_csv(path, schema=None, required=True):
    """Rows of a CSV as dicts with typed values. Raises ReportError naming the file for a
    missing file (if required), an empty file, a header without rows, a missing column, a
    row with the wrong number of fields or a value of the wrong type."""
    name = os.path.basename(path)
    if not os.path.exists(path):
        if required:
            raise ReportError(f"{path}: missing (the manifest lists it)")
        return []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            lines = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ReportError(f"{path}: cannot be read ({e})") from None
    if not lines or not any(x.strip() for x in lines[0]):
        raise ReportError(f"{path}: empty (no header)")
    header = lines[0]
    body = [(i + 2, ln) for i, ln in enumerate(lines[1:]) if ln]
    if not body:
        raise ReportError(f"{path}: header only, no rows")
    conv = {}
    if schema:
        cols = parse_schema(schema) if isinstance(schema, str) else schema
        missing = [c for c, _ in cols if c not in header]
        if missing:
            raise ReportError(f"{path}: malformed header, missing column(s) {', '.join(missing)}")
        conv = dict(cols)
    rows = []
    for lineno, ln in body:
        if len(ln) != len(header):
            raise ReportError(f"{path}:{lineno}: malformed row, {len(ln)} fields for {len(header)} columns")
        r = {}
        for h, v in zip(header, ln):
            c = conv.get(h)
            if c is None:
                r[h] = v
                continue
            try:
                r[h] = c(v)
            except ValueError:
                raise ReportError(f"{path}:{lineno}: malformed value {v!r} in column {h} of {name}") from None
        rows.append(r)
    return rows


# ---- figures ---------------------------------------------------------------------------------

FAIL_COLOR = "0.45"
FONT_PT = 11


def style():
    """Import matplotlib (Agg) with the report's style, or return None if it is missing."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    plt.rcParams.update({
        "font.size": FONT_PT,
        "axes.titlesize": FONT_PT + 0.5,
        "axes.labelsize": FONT_PT,
        "xtick.labelsize": 10,
        "ytick.labelsize": 10,
        "legend.fontsize": 10,
        "legend.title_fontsize": 10,
        "figure.titlesize": FONT_PT + 2,
        "figure.constrained_layout.use": True,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "savefig.dpi": 150,
        # Fixed ids in SVG output, so a rerun writes the same bytes.
        "svg.hashsalt": "epinet-report",
        "svg.fonttype": "path",
        "path.simplify": True,
    })
    return plt


def readable_log_axes(fig):
    """Gives every logarithmic axis of `fig` at least two labelled ticks. Over less than two
    powers of ten matplotlib labels one tick at most (or, below a decade, crowded minor ones), which
    gives no scale; there the ticks go to 1, 2 and 5 × 10^k, all labelled, where two or more of them
    fall in the range."""
    import math
    from matplotlib.ticker import LogFormatterSciNotation, LogLocator, NullFormatter
    for ax in fig.axes:
        for axis, scale, lim in ((ax.xaxis, ax.get_xscale(), ax.get_xlim()), (ax.yaxis, ax.get_yscale(), ax.get_ylim())):
            lo, hi = sorted(lim)
            if scale != "log" or not (lo > 0 and math.isfinite(lo) and math.isfinite(hi)):
                continue
            ks = range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
            if sum(lo <= 10.0 ** k <= hi for k in ks) >= 2:
                continue
            if sum(lo <= m * 10.0 ** k <= hi for k in ks for m in (1, 2, 5)) < 2:
                continue
            axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(math.inf, math.inf)))
            axis.set_minor_formatter(NullFormatter())


def save_figure(plt, fig, d, name):
    """`name`.png (150 dpi) and `name`.svg, atomically, without timestamps (byte-identical on a
    rerun). Returns the PNG's path."""
    readable_log_axes(fig)
    out = {}
    for ext, meta in (("png", {"Software": None}), ("svg", {"Date": None, "Creator": None})):
        path = os.path.join(d, f"{name}.{ext}")
        tmp = f"{path}.tmp.{ext}"
        fig.savefig(tmp, format=ext, dpi=150, metadata=meta)
        os.replace(tmp, path)
        out[ext] = path
        # The layout is settled by the first save; keep it for the second (same size in inches),
        # which halves the time constrained_layout takes.
        fig.set_layout_engine("none")
    plt.close(fig)
    return out["png"]


def fail_style(status=None):
    """Keyword arguments of a failed run's line: grey, dashed, x markers, never a colour of
    a result."""
    return dict(color=FAIL_COLOR, ls="--", lw=1.0, marker="x", ms=6, mew=1.5, alpha=0.9)


def panel_message(ax, text, color="firebrick"):
    """An empty panel that says why it is empty."""
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    for s in ax.spines.values():
        s.set_color(color)
        s.set_linestyle("--")
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", wrap=True, color=color,
            fontsize=FONT_PT)


STATUS_CODES = {"rank_deficient": "RD", "fell": "F", "diverged": "D", "max_iter": "M", "unknown": "?", "": "?"}
STATUS_LEGEND = "cell: converged/runs; failed: RD rank-deficient, F fell, D diverged, M max_iter"


def status_cell_text(statuses):
    """'2/2' when every run converged, '0/2 RD' or '1/3 F D' otherwise (a code per failed run's
    status, with a count where one repeats)."""
    n_ok = sum(is_ok(s) for s in statuses)
    parts = [f"{n}{STATUS_CODES.get(s, s[:2].upper())}" if n > 1 else STATUS_CODES.get(s, s[:2].upper())
             for s, n in status_counts(statuses).items()]
    return f"{n_ok}/{len(statuses)}" + ("\n" + " ".join(parts) if parts else "")


def status_grid(ax, rows, cols, cells, col_labels):
    """A table of run outcomes: one row per series (`rows`: labels), one column per setting;
    cells[(ri, ci)] = statuses. Green where every run converged, grey shades by the failed
    share. Failed runs appear here, as counts, and never as values on a data axis."""
    import matplotlib.colors as mcolors
    from matplotlib.patches import Rectangle
    ax.set_xlim(-0.5, len(cols) - 0.5)
    ax.set_ylim(len(rows) - 0.5, -0.5)
    ok_c, bad_c = mcolors.to_rgb("#d9f2dd"), mcolors.to_rgb("0.62")
    for (ri, ci), sts in cells.items():
        if not sts:
            continue
        frac = 1 - sum(is_ok(s) for s in sts) / len(sts)
        col = tuple(a + (b - a) * frac for a, b in zip(ok_c, bad_c))
        ax.add_patch(Rectangle((ci - 0.5, ri - 0.5), 1, 1, facecolor=col, edgecolor="white", lw=1.5))
        ax.text(ci, ri, status_cell_text(sts), ha="center", va="center", fontsize=10, linespacing=1.0)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(rows, fontsize=10)
    ax.set_xticks(range(len(cols)))
    ax.set_xticklabels(col_labels, fontsize=10)
    ax.grid(False)
    ax.tick_params(length=0)
