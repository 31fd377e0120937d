"""Regions of attraction (`epinet roa`, docs/roa.md) for plot_roa.py and report.py: reading the
slice from either layout into one RoaData, and the one drawing both scripts use.

Two layouts hold the same data:
* an `epinet roa` directory: roa.csv (every grid point on MuJoCo and on the linearisation) and
  roa.json (axes, per-controller counts and basin, the certificates with their P_slice);
* the tables of an `epinet reproduce` directory: roa, roa_axes, roa_certificates, roa_summary.

A certified set is an ellipse in the slice, {d : d' P_slice d < level} with d = (x, y) in the
axes' display units; a sampled certificate is evidence, not a proof, and a grid point inside it
that did not return on MuJoCo (inside_not_returned > 0) is a bug, said in red on its panel.
"""
import math
import os

from report_lib import ReportError, read_csv, read_json

OUTCOMES = ("returned", "fell", "diverged", "limit", "stayed")
ROA_PLANTS = ("mujoco", "linearised")
SOURCES = ("lyapunov", "learned_H")
SOURCE_WORDS = {"lyapunov": "Lyapunov (known model)", "learned_H": "learned H (model-free)"}
# Flat colours of the outcomes that are not a return (the returns are shaded by their time).
OUTCOME_COLORS = {"fell": "#cfcfcf", "diverged": "#e9a3a3", "limit": "#f3c98b", "stayed": "#c5b5dd"}
OUTCOME_WORDS = {"fell": "fell", "diverged": "diverged", "limit": "no return, a limit active",
                 "stayed": "no return, no limit active"}
CERT_STYLE = {"lyapunov": dict(color="black", ls="-", lw=1.8), "learned_H": dict(color="#c2185b", ls="--", lw=2.0)}
LINEAR_STYLE = dict(color="#e65100", ls="-.", lw=2.0)
BASIN_COLOR = "#00c853"
RETURN_CMAP = "Blues"
BUG_COLOR = "firebrick"

# `epinet roa`'s roa.csv (limit_steps is not drawn).
ROA_DIR_CSV = "controller,plant,ix:i,iy:i,x:f,y:f,outcome,time_to_return_s:f"


class RoaData:
    """One slice: axes {"x"|"y": {name, unit, lo, hi, points}}, the controllers in order,
    grid[(controller, plant)][(ix, iy)] = (x, y, outcome, time_to_return), certs[controller] =
    [certificate dicts in SOURCES order] and summary[(controller, plant)] = {returned_fraction,
    basin_x (None: no basin)}."""

    def __init__(self, axes, controllers, grid, certs, summary):
        self.axes, self.controllers, self.grid, self.certs, self.summary = axes, controllers, grid, certs, summary

    def returned_fraction(self, c, plant):
        """From the summary where it has one, else from the grid points."""
        v = self.summary.get((c, plant), {}).get("returned_fraction")
        if v is not None and math.isfinite(v):
            return v
        pts = self.grid.get((c, plant), {})
        return sum(p[2] == "returned" for p in pts.values()) / len(pts) if pts else None

    def basin_x(self, c, plant="mujoco"):
        return self.summary.get((c, plant), {}).get("basin_x")


def _none_if_nan(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def check_points(rows, path, nx, ny, tkey):
    """The grid rows `rows` of `path` as RoaData.grid and the controllers in order. Raises
    ReportError naming the file for a plant or outcome word it does not know, an index off the
    grid or a point given twice."""
    name = os.path.basename(path)
    grid, controllers = {}, []
    for i, r in enumerate(rows, start=1):
        where = f"{path}: row {i}"
        if r["plant"] not in ROA_PLANTS:
            raise ReportError(f"{where}: unknown plant {r['plant']!r} in {name} (expected {' or '.join(ROA_PLANTS)})")
        if r["outcome"] not in OUTCOMES:
            raise ReportError(f"{where}: unknown outcome {r['outcome']!r} in {name} (expected one of "
                              f"{', '.join(OUTCOMES)})")
        if not (0 <= r["ix"] < nx and 0 <= r["iy"] < ny):
            raise ReportError(f"{where}: grid index ({r['ix']}, {r['iy']}) off the {nx}x{ny} grid in {name}")
        cell = grid.setdefault((r["controller"], r["plant"]), {})
        if (r["ix"], r["iy"]) in cell:
            raise ReportError(f"{where}: grid point ({r['ix']}, {r['iy']}) of {r['controller']} on {r['plant']} "
                              f"given twice in {name}")
        cell[(r["ix"], r["iy"])] = (r["x"], r["y"], r["outcome"], r[tkey])
        if r["controller"] not in controllers:
            controllers.append(r["controller"])
    return grid, controllers


def from_roa_dir(d):
    """RoaData of an `epinet roa` output directory (roa.csv + roa.json)."""
    path = os.path.join(d, "roa.csv")
    rows = read_csv(path, ROA_DIR_CSV)
    jpath = os.path.join(d, "roa.json")
    info = read_json(jpath, "written by epinet roa with roa.csv")
    try:
        n = int(info["points"])
        axes = {}
        for key, a in zip(("x", "y"), info["axes"]):
            axes[key] = {"name": str(a["name"]), "unit": str(a["unit"]), "lo": float(a["lo"]), "hi": float(a["hi"]),
                         "points": n}
        if len(axes) != 2:
            raise ValueError("two axes expected")
        ctrl_info = info["controllers"]
        grid, controllers = check_points(rows, path, n, n, "time_to_return_s")
        certs, summary = {}, {}
        for c in controllers:
            ci = ctrl_info[c]
            for plant in ROA_PLANTS:
                p = ci["plants"][plant]
                summary[(c, plant)] = {"returned_fraction": float(p["returned_fraction"]),
                                       "basin_x": _none_if_nan(p.get("basin_along_x_at_y0"))}
            certs[c] = []
            for src in SOURCES:
                j = ci.get("certificates", {}).get(src)
                if j is None:
                    continue
                if not j.get("available"):
                    certs[c].append({"source": src, "available": False, "why_not": str(j.get("why_not", ""))})
                    continue
                P = [[float(v) for v in row] for row in j["P_slice"]]
                if len(P) != 2 or any(len(row) != 2 for row in P):
                    raise ValueError(f"P_slice of {c}/{src} is not 2x2")
                certs[c].append({"source": src, "available": True, "level": float(j["level"]), "P": P,
                                 "at_sampled_bound": bool(j.get("at_sampled_bound")),
                                 "slice_fraction": float(j["slice_fraction"]),
                                 "basin_fraction": _none_if_nan(j.get("basin_fraction")),
                                 "inside_not_returned": int(j.get("inside_not_returned", 0)),
                                 "violations": int(j.get("violations", 0)),
                                 "samples_full": int(j.get("samples_full", 0))})
    except (KeyError, TypeError, ValueError, IndexError) as e:
        what = f"key {e.args[0]!r}" if isinstance(e, KeyError) else str(e)
        raise ReportError(f"{jpath}: malformed ({what})") from None
    return RoaData(axes, controllers, grid, certs, summary)


def from_tables(t, names=("roa", "roa_axes", "roa_certificates", "roa_summary")):
    """RoaData from an `epinet reproduce` directory's tables (report.load): roa, roa_axes,
    roa_certificates, roa_summary."""
    roa_n, axes_n, cert_n, sum_n = names
    axes = {}
    for r in t[axes_n]:
        if r["axis"] not in ("x", "y"):
            raise ReportError(f"{axes_n}.csv: unknown axis {r['axis']!r} (expected x or y)")
        axes[r["axis"]] = {"name": r["name"], "unit": r["unit"], "lo": r["lo"], "hi": r["hi"], "points": r["points"]}
    if set(axes) != {"x", "y"}:
        raise ReportError(f"{axes_n}.csv: needs one row for axis x and one for axis y")
    grid, controllers = check_points(t[roa_n], f"{roa_n}.csv", axes["x"]["points"], axes["y"]["points"],
                                     "time_to_return")
    summary = {(r["controller"], r["plant"]): {"returned_fraction": r["returned_fraction"],
                                                "basin_x": _none_if_nan(r["basin_x"])} for r in t[sum_n]}
    certs = {}
    for r in t[cert_n]:
        if r["source"] not in SOURCES:
            raise ReportError(f"{cert_n}.csv: unknown certificate source {r['source']!r} (expected "
                              f"{' or '.join(SOURCES)})")
        e = {"source": r["source"], "available": bool(r["available"])}
        if e["available"]:
            e.update({"level": r["level"], "P": [[r["p_xx"], r["p_xy"]], [r["p_xy"], r["p_yy"]]],
                      "at_sampled_bound": bool(r["at_sampled_bound"]), "slice_fraction": r["slice_fraction"],
                      "basin_fraction": _none_if_nan(r["basin_fraction"]),
                      "inside_not_returned": r["inside_not_returned"], "violations": r["violations"],
                      "samples_full": r["samples_full"]})
        certs.setdefault(r["controller"], []).append(e)
    for c in certs:
        certs[c].sort(key=lambda e: SOURCES.index(e["source"]))
        if c not in controllers:
            controllers.append(c)
    return RoaData(axes, controllers, grid, certs, summary)


# ---- words -------------------------------------------------------------------------------------

def pct(v, spec=".1f"):
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{100 * v:{spec}} %"


def axis_label(a):
    return f"{a['name']} ({a['unit']})" if a.get("unit") else a["name"]


def bug_text(cert):
    """'' or the red line of a certificate with grid points inside it that did not return."""
    n = cert.get("inside_not_returned", 0) if cert.get("available") else 0
    if n <= 0:
        return ""
    return (f"{SOURCE_WORDS.get(cert['source'], cert['source'])}: {n} certified grid point"
            f"{'' if n == 1 else 's'} did not return (a bug)")


def cert_label(cert):
    word = SOURCE_WORDS.get(cert["source"], cert["source"])
    if not cert.get("available"):
        return f"{word}: no certificate" + (f" ({cert['why_not']})" if cert.get("why_not") else "")
    ge = "≥ " if cert.get("at_sampled_bound") else ""  # no sampled state broke it: the set may be larger
    basin = f", {ge}{pct(cert['basin_fraction'])} of the basin" if cert.get("basin_fraction") is not None else ""
    return f"{word}: {ge}{pct(cert['slice_fraction'])} of the slice{basin}"


# ---- drawing -----------------------------------------------------------------------------------

def _edges(centres, lo, hi):
    """Cell edges around sorted grid centres, the outer ones at the centres' mirror images."""
    if len(centres) == 1:
        return [lo, hi] if hi > lo else [centres[0] - 0.5, centres[0] + 0.5]
    mids = [(a + b) / 2 for a, b in zip(centres, centres[1:])]
    return [centres[0] - (mids[0] - centres[0])] + mids + [centres[-1] + (centres[-1] - mids[-1])]


def _centres(pts, n, k):
    """Grid coordinate k (0: x, 1: y) of each index 0..n-1 from the points (None where missing)."""
    out = [None] * n
    for (ix, iy), p in pts.items():
        out[ix if k == 0 else iy] = p[k]
    return out


def ellipse_points(P, level, n=181):
    """Boundary of {d : d' P d < level} as (xs, ys), or None where P is not positive definite or
    the level is not positive (nothing to draw)."""
    a, b, c = P[0][0], 0.5 * (P[0][1] + P[1][0]), P[1][1]
    if not all(math.isfinite(v) for v in (a, b, c, level)) or level <= 0:
        return None
    # Eigenvalues and vectors of the symmetric 2x2 [[a, b], [b, c]].
    tr, det = a + c, a * c - b * b
    disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
    l1, l2 = tr / 2 + disc, tr / 2 - disc
    if l2 <= 0:
        return None
    phi = 0.5 * math.atan2(2 * b, a - c)  # direction of the eigenvector of l1
    r1, r2 = math.sqrt(level / l1), math.sqrt(level / l2)
    cs, sn = math.cos(phi), math.sin(phi)
    xs, ys = [], []
    for i in range(n):
        t = 2 * math.pi * i / (n - 1)
        u, v = r1 * math.cos(t), r2 * math.sin(t)
        xs.append(cs * u - sn * v)
        ys.append(sn * u + cs * v)
    return xs, ys


def _time_range(data):
    ts = [p[3] for (c, pl), pts in data.grid.items() if pl == "mujoco" for p in pts.values()
          if p[2] == "returned" and math.isfinite(p[3])]
    if not ts:
        return 0.0, 1.0
    lo, hi = min(ts), max(ts)
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


def draw_panel(plt, ax, data, c, norm, cmap):
    """One controller's MuJoCo map with the linear basin's boundary, the certified ellipses and
    the 1-D basin along x at y = 0. Returns (returned-shading mappable or None, bug lines)."""
    import matplotlib.colors as mcolors
    import matplotlib.patheffects as pe
    import numpy as np
    from matplotlib.lines import Line2D
    ax_x, ax_y = data.axes["x"], data.axes["y"]
    nx, ny = ax_x["points"], ax_y["points"]
    muj = data.grid.get((c, "mujoco"), {})
    lin = data.grid.get((c, "linearised"), {})
    both = {**lin, **muj}
    xc = _centres(both, nx, 0)
    yc = _centres(both, ny, 1)
    # A grid coordinate no point gives is the even spacing of its axis.
    for cs, a, n in ((xc, ax_x, nx), (yc, ax_y, ny)):
        for i, v in enumerate(cs):
            if v is None:
                cs[i] = a["lo"] + (a["hi"] - a["lo"]) * i / max(n - 1, 1)
    xe, ye = _edges(xc, ax_x["lo"], ax_x["hi"]), _edges(yc, ax_y["lo"], ax_y["hi"])
    t = np.full((ny, nx), np.nan)
    code = np.full((ny, nx), np.nan)
    flat = [o for o in OUTCOMES if o != "returned"]
    for (ix, iy), p in muj.items():
        if p[2] == "returned":
            t[iy, ix] = p[3] if math.isfinite(p[3]) else norm.vmax
        else:
            code[iy, ix] = flat.index(p[2])
    ax.grid(False)
    mappable = None
    if np.isfinite(t).any():
        mappable = ax.pcolormesh(xe, ye, np.ma.masked_invalid(t), cmap=cmap, norm=norm, shading="flat")
    if np.isfinite(code).any():
        ax.pcolormesh(xe, ye, np.ma.masked_invalid(code), shading="flat",
                      cmap=mcolors.ListedColormap([OUTCOME_COLORS[o] for o in flat]),
                      norm=mcolors.BoundaryNorm([i - 0.5 for i in range(len(flat) + 1)], len(flat)))
    handles = []
    # The linearisation's basin: the 0.5 contour of its returned indicator on the grid centres.
    z = np.zeros((ny, nx))
    for (ix, iy), p in lin.items():
        z[iy, ix] = 1.0 if p[2] == "returned" else 0.0
    n_lin = int(z.sum())
    if lin and 0 < n_lin < nx * ny:
        ax.contour(xc, yc, z, levels=[0.5], colors=[LINEAR_STYLE["color"]], linestyles=[LINEAR_STYLE["ls"]],
                   linewidths=[LINEAR_STYLE["lw"]])
        lin_word = "linearisation's basin (boundary)"
    elif lin:
        lin_word = "linearisation: " + ("every start returns" if n_lin else "no start returns")
    else:
        lin_word = "linearisation: no data"
    handles.append(Line2D([], [], label=lin_word, **LINEAR_STYLE))
    bugs = []
    for cert in data.certs.get(c, []):
        st = CERT_STYLE.get(cert["source"], dict(color="0.2", ls=":", lw=1.8))
        lab = cert_label(cert)
        pts = ellipse_points(cert["P"], cert["level"]) if cert.get("available") else None
        if pts is not None:
            ax.plot(pts[0], pts[1], **st)
        elif cert.get("available"):
            lab += " (not drawn: P_slice not positive definite)"
        handles.append(Line2D([], [], label=lab, **(st if pts is not None else dict(color="none"))))
        if bug_text(cert):
            bugs.append(bug_text(cert))
    # The 1-D basin along x at y = 0, on the grid row nearest y = 0 (as epinet roa counts it).
    b = data.basin_x(c)
    y0 = min(yc, key=abs)
    along = f"basin along {ax_x['name']} at {ax_y['name']} = 0"
    stroke = [pe.Stroke(linewidth=7, foreground="white"), pe.Normal()]
    if b is not None:
        ax.plot([0, b], [y0, y0], color=BASIN_COLOR, lw=4.5, solid_capstyle="butt", path_effects=stroke, zorder=4)
        end = " ≥ " if b >= ax_x["hi"] else " "  # every start up to the grid's end returned
        handles.append(Line2D([], [], color=BASIN_COLOR, lw=4.5, label=f"{along}: 0 to{end}{b:g} {ax_x['unit']}"))
    else:
        handles.append(Line2D([], [], color="none", label=f"{along}: none (the start at 0 does not return)"))
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_xlabel(axis_label(ax_x))
    ax.set_ylabel(axis_label(ax_y))
    m, lf = data.returned_fraction(c, "mujoco"), data.returned_fraction(c, "linearised")
    title = f"{c}\nreturned: {pct(m)} on MuJoCo, {pct(lf)} on the linearisation"
    if bugs:  # above the map, not over it: the title, in red, and a red frame
        ax.set_title(title + "\n" + "\n".join(bugs), fontsize=11, color=BUG_COLOR, fontweight="bold")
        for s in ax.spines.values():
            s.set_color(BUG_COLOR)
            s.set_linewidth(2)
    else:
        ax.set_title(title, fontsize=11)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=9, frameon=False,
              handlelength=2.6)
    return mappable, bugs


def draw_roa(plt, data, title=None):
    """The figure: one panel per controller (up to three per row), a shared colorbar of the
    time to return, a legend of the outcomes' flat colours. Returns the figure."""
    import matplotlib.colors as mcolors
    from matplotlib.patches import Patch
    ctrls = data.controllers
    ncol = min(3, max(1, len(ctrls)))
    nrow = (len(ctrls) + ncol - 1) // ncol
    fig = plt.figure(figsize=(5.3 * ncol + 1.2, 5.9 * nrow + 1.2))
    # A last, short row holds the legend of the outcomes' flat colours, below every panel.
    gs = fig.add_gridspec(nrow + 1, ncol, height_ratios=[1.0] * nrow + [0.06])
    axes = [[fig.add_subplot(gs[r, k]) for k in range(ncol)] for r in range(nrow)]
    leg_ax = fig.add_subplot(gs[nrow, :])
    leg_ax.axis("off")
    lo, hi = _time_range(data)
    norm = mcolors.Normalize(vmin=lo, vmax=hi)
    import matplotlib
    base = matplotlib.colormaps[RETURN_CMAP]
    # The light end of the map is left out: a quick return stays distinct from the flat colours.
    cmap = mcolors.ListedColormap([base(0.3 + 0.7 * i / 255) for i in range(256)], name="returned")
    mappable = None
    flat_seen = set()
    for i, c in enumerate(ctrls):
        ax = axes[i // ncol][i % ncol]
        m, _ = draw_panel(plt, ax, data, c, norm, cmap)
        mappable = mappable or m
        flat_seen |= {p[2] for p in data.grid.get((c, "mujoco"), {}).values()}
    for j in range(len(ctrls), nrow * ncol):
        axes[j // ncol][j % ncol].axis("off")
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=[a for row in axes for a in row], shrink=0.8, pad=0.02)
        cb.set_label("time to return on MuJoCo (s)")
    patches = [Patch(facecolor=OUTCOME_COLORS[o], edgecolor="0.5", label=f"MuJoCo: {OUTCOME_WORDS[o]}")
               for o in OUTCOMES if o != "returned" and o in flat_seen]
    if patches:
        leg_ax.legend(handles=patches, loc="center", ncol=len(patches), fontsize=10, frameon=False)
    fig.suptitle(title or ("Regions of attraction on the slice %s × %s\nMuJoCo's map (returns shaded by their time), "
                           "the linear prediction and the certified sets" % (data.axes["x"]["name"],
                                                                             data.axes["y"]["name"])))
    return fig


# ---- the reproduce report's section (report.py) ------------------------------------------------

REPORT_TABLES = ("roa", "roa_axes", "roa_certificates", "roa_summary")
REFERENCE = "W_star_mujoco"  # W* of MuJoCo's discrete linearisation: what the curriculum is measured against


def has_roa(t):
    """Whether a reproduce directory's tables (report.load) hold the slice: all four ROA tables."""
    return all(t.get(n) for n in REPORT_TABLES)


def fmt_basin_x(data, c, plant="mujoco"):
    """The 1-D basin along x at y = 0 in the x axis' unit; '≥' where it reaches the grid's end."""
    b = data.basin_x(c, plant)
    a = data.axes["x"]
    if b is None:
        return "none (the start at 0 does not return)"
    from report_lib import fmt_censored
    return fmt_censored(b, a["hi"] if b >= a["hi"] else None, "g", f" {a['unit']}")


def cert_cell(cert):
    """'2.9 % / 12.6 %' (share of the slice / of the basin); '≥' on both where the level is the
    largest sampled one, so the certified set may be larger; 'not available' without P."""
    if cert is None:
        return "–"
    if not cert.get("available"):
        return "not available"
    ge = "≥ " if cert.get("at_sampled_bound") else ""
    return f"{ge}{pct(cert['slice_fraction'])} / {ge}{pct(cert['basin_fraction'])}"


def controller_rows(data):
    """Rows of the report's table: one per controller, and the controllers whose certificates have
    grid points inside that did not return (a bug)."""
    from report_doc import strong
    rows, bad = [], []
    for c in data.controllers:
        by = {e["source"]: e for e in data.certs.get(c, [])}
        wrong = [e for e in by.values() if bug_text(e)]
        if wrong:
            bad.append(c)
            flag = strong("; ".join(f"{e['inside_not_returned']} in {SOURCE_WORDS[e['source']]}: a bug" for e in wrong))
        else:
            flag = "0" if by else "–"
        rows.append([c, pct(data.returned_fraction(c, "mujoco")), pct(data.returned_fraction(c, "linearised")),
                     fmt_basin_x(data, c, "mujoco"), fmt_basin_x(data, c, "linearised"),
                     cert_cell(by.get("lyapunov")), cert_cell(by.get("learned_H")), flag])
    return rows, bad


def reference_basin(data):
    """(basin along x at y = 0 on MuJoCo of W*_MuJoCo, its returned share) or (None, None)."""
    if data is None or REFERENCE not in data.controllers:
        return None, None
    return data.basin_x(REFERENCE), data.returned_fraction(REFERENCE, "mujoco")


def stage_word(r):
    return f"stage {r['stage']}, θmax {r['theta0_max_deg']:g}°"


def curriculum_sentence(cur, data):
    """What the curriculum's data show, in plain words, from the data: how many stages converged,
    their error, and whether a converged stage's basin beats W*_MuJoCo's from the ROA table."""
    from report_lib import fmt_range, is_ok, status_word
    stages = sorted(cur, key=lambda r: r["stage"])
    ok = [r for r in stages if is_ok(r["status"])]
    bad = [r for r in stages if not is_ok(r["status"])]
    s = f"{len(ok)} of {len(stages)} curriculum stages converged"
    if bad:
        s += " (" + "; ".join(f"stage {r['stage']} at θmax {r['theta0_max_deg']:g}° {status_word(r['status'])}"
                              for r in bad) + \
             ": no result, left out of every comparison)"
    if not ok:
        return s + "."
    s += f"; ‖W−W*‖/‖W*‖ of MuJoCo's linearisation {fmt_range([r['W_rel_err'] for r in ok], '.1e')}"
    best = max(ok, key=lambda r: (r["basin_deg"] if math.isfinite(r["basin_deg"]) else -math.inf, -r["stage"]))
    ref, ref_share = reference_basin(data)
    if not math.isfinite(best["basin_deg"]):
        return s + "; no converged stage has a basin along θ."
    s += f"; the largest basin along θ at θ̇ = 0 is {best['basin_deg']:g}° ({stage_word(best)})"
    if data is None or REFERENCE not in data.controllers:
        return s + ". W*_MuJoCo is not in this directory's ROA table: there is no basin to compare it with."
    if data.axes["x"]["unit"] != "deg":
        return s + (f". The ROA slice's x axis is {axis_label(data.axes['x'])}, not an angle in degrees: its basins "
                    "are not compared with the stages'.")
    if ref is None:
        return s + ". W*_MuJoCo has no basin along θ on MuJoCo (its start at 0 does not return)."
    beat = [r for r in ok if math.isfinite(r["basin_deg"]) and r["basin_deg"] > ref]
    if beat:
        s += (f": {len(beat)} of {len(ok)} converged stages {'has' if len(beat) == 1 else 'have'} a larger basin "
              f"on MuJoCo than W*_MuJoCo "
              f"({ref:g}°, the optimum of the linear theory)")
    elif any(r["basin_deg"] == ref for r in ok):
        s += f": no stage beats W*_MuJoCo's basin on MuJoCo ({ref:g}°); the best matches it"
    else:
        s += f": no stage reaches W*_MuJoCo's basin on MuJoCo ({ref:g}°)"
    shares = [r for r in ok if math.isfinite(r["returned_fraction"])]
    if shares and ref_share is not None:
        top = max(shares, key=lambda r: (r["returned_fraction"], -r["stage"]))
        s += (f"; the largest share of the ROA slice that returns on MuJoCo is {pct(top['returned_fraction'])} "
              f"({stage_word(top)}), against {pct(ref_share)} under W*_MuJoCo")
    return s + "."


def curriculum_rows(cur):
    from report_lib import fmt_num, is_ok
    rows = []
    for r in sorted(cur, key=lambda r: r["stage"]):
        ok = is_ok(r["status"])

        def val(v, f):  # a failed stage's measurements are of its last iterate: no result
            return f(v) if ok else "–"
        rows.append([str(r["stage"]), f"{r['theta0_max_deg']:g}°", r["status"] or "–", str(r["iterations"]),
                     str(r["samples"]),
                     fmt_num(r["W_rel_err"]) if ok else f"– (failed; last iterate {fmt_num(r['W_rel_err'])})",
                     val(r["basin_deg"], lambda v: f"{v:g}°" if math.isfinite(v) else "none"),
                     val(r["returned_fraction"], pct), val(r["certified_fraction"], pct),
                     "success" if r["task_success"] else "failed"])
    return rows


def section(doc, data, cur):
    """The report's "Regions of attraction" section: the per-controller table of the slice
    (data: RoaData or None) and the curriculum's table and sentence (cur: rows or [])."""
    from report_doc import code
    doc.heading(2, "Regions of attraction (MuJoCo cart-pole)")
    if data is not None:
        ax_x, ax_y = data.axes["x"], data.axes["y"]
        rows, bad = controller_rows(data)
        along = f"basin along {ax_x['name']} at {ax_y['name']} = 0"
        doc.table(["controller", "returned on MuJoCo", "on the linearisation", f"{along}, MuJoCo", "linearisation",
                   "Lyapunov certificate: slice / basin", "learned-H certificate: slice / basin",
                   "certified, did not return"], rows,
                  caption=[f"Each controller run noise-free from every point of a {ax_x['points']}×{ax_y['points']} "
                           f"grid on the slice {ax_x['name']} ∈ [{ax_x['lo']:g}, {ax_x['hi']:g}] {ax_x['unit']} × "
                           f"{ax_y['name']} ∈ [{ax_y['lo']:g}, {ax_y['hi']:g}] {ax_y['unit']}, on MuJoCo and on "
                           "MuJoCo's own linearisation; the basin is the largest start ≥ 0 up to which every start "
                           "returns (“≥” at the grid's end). A certificate is the largest level V < c on which V "
                           "decreased over one control period at every sampled state: evidence, not a proof; its "
                           "share of the slice and of the MuJoCo basin (“≥” where no sample broke it). A grid point "
                           "inside a certified set that did not return is a bug and is in bold. As ",
                           code("epinet roa"), " computes it (docs/roa.md)."])
        if bad:
            doc.para(f"Warning: the certificate of {', '.join(bad)} contains grid points that did not return on "
                     "MuJoCo; a certificate must not, so this is a bug in the certification, not a finding.")
    if cur:
        doc.table(["stage", "θmax", "status", "episodes", "samples", "‖W−W*‖/‖W*‖", "basin along θ", "ROA slice returned",
                   "certified (learned H)", "task"], curriculum_rows(cur),
                  caption="Curriculum on MuJoCo: each stage learns at θ0 ~ U(−θmax, θmax) from the previous stage's W; "
                          "‖W−W*‖/‖W*‖ against W* of MuJoCo's linearisation; the basin along θ at θ̇ = 0 and the "
                          "shares of the ROA slice that return on MuJoCo and that the learned-H certificate covers. "
                          "A stage that did not converge has no result, only the error of its last iterate.")
        doc.para(curriculum_sentence(cur, data))


def fig_roa(F, data):
    fig = draw_roa(F.plt, data)
    ax_x, ax_y = data.axes["x"], data.axes["y"]
    F.add(fig, "fig_roa",
          f"Regions of attraction on the slice {ax_x['name']} × {ax_y['name']}, one panel per controller: MuJoCo's "
          "map (returns shaded by their time to return, the other outcomes in flat colours), the boundary of the "
          "linearisation's basin (dash-dot), the certified ellipses (Lyapunov solid, learned H dashed, with their "
          "shares of the slice and of the basin) and the 1-D basin along the x axis at y = 0 (green); a panel "
          "titled in red has a certificate containing a point that did not return.",
          "Maps of the returned and lost initial states per controller with the linear basin's boundary and the "
          "certified ellipses")


def fig_curriculum(F, cur, data):
    """‖W−W*‖/‖W*‖ per stage (log), the basin along θ and the ROA shares per stage, against
    W*_MuJoCo's where the ROA table has it; failed stages grey ×, never joined to the results."""
    from matplotlib.lines import Line2D
    from report_lib import fail_style, is_ok
    plt = F.plt
    stages = sorted(cur, key=lambda r: r["stage"])
    ok = [r for r in stages if is_ok(r["status"])]
    bad = [r for r in stages if not is_ok(r["status"])]
    ref, ref_share = reference_basin(data)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.6))
    ticks = [r["stage"] for r in stages]
    labels = [f"{r['stage']}\n≤ {r['theta0_max_deg']:g}°" for r in stages]
    fail_kw = {k: v for k, v in fail_style().items() if k not in ("ls", "lw")}

    def series(ax, key, scale=1.0, color="C0", marker="o", label=None, log=False):
        pts = [(r["stage"], r[key] * scale) for r in ok if math.isfinite(r[key]) and (not log or r[key] > 0)]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", marker=marker, color=color, ms=6, label=label)
        fpts = [(r["stage"], r[key] * scale) for r in bad if math.isfinite(r[key]) and (not log or r[key] > 0)]
        ax.plot([p[0] for p in fpts], [p[1] for p in fpts], ls="none", **fail_kw)

    ax = axes[0]
    series(ax, "W_rel_err", log=True, label="converged stage")
    ax.set_yscale("log")
    ax.set_ylabel("‖W − W*‖ / ‖W*‖")
    ax.set_title("error against W* of MuJoCo's linearisation")
    ax = axes[1]
    series(ax, "basin_deg", label="basin of the stage's W")
    if ref is not None:
        ax.axhline(ref, color="k", ls=":", lw=1.5, label=f"W*_MuJoCo: {ref:g}°")
    ax.set_ylabel("basin along θ at dθ/dt = 0, MuJoCo (deg)")
    ax.set_title("basin along θ per stage")
    ax = axes[2]
    series(ax, "returned_fraction", 100, label="ROA slice: returned on MuJoCo")
    series(ax, "certified_fraction", 100, color="C3", marker="s", label="ROA slice: certified (learned H)")
    if ref_share is not None:
        ax.axhline(100 * ref_share, color="k", ls=":", lw=1.5, label=f"W*_MuJoCo returned: {pct(ref_share)}")
    ax.set_ylabel("share of the ROA slice (%)")
    ax.set_title("ROA shares per stage")
    fail_handle = Line2D([], [], ls="none", label="stage that did not converge (not a result)", **fail_kw)
    for ax in axes:
        ax.set_xticks(ticks)
        ax.set_xticklabels(labels)
        ax.set_xlabel("stage (θmax of its training)")
        if len(ticks) == 1:
            ax.set_xlim(ticks[0] - 1, ticks[0] + 1)
        h, lab = ax.get_legend_handles_labels()
        if bad:
            h, lab = h + [fail_handle], lab + [fail_handle.get_label()]
        if h:
            ax.legend(h, lab, loc="upper center", bbox_to_anchor=(0.5, -0.22), fontsize=9, frameon=False)
    n_bad = len(bad)
    fig.suptitle("Curriculum on MuJoCo: " + (f"{len(ok)} of {len(stages)} stages converged" +
                                              (f", {n_bad} failed (grey ×)" if n_bad else "")))
    F.add(fig, "fig_curriculum",
          "Curriculum on MuJoCo per stage: the error against W* of MuJoCo's linearisation (log), the basin along θ "
          "at θ̇ = 0 and the shares of the ROA slice that return and that the learned-H certificate covers, against "
          "W*_MuJoCo's (dotted) where the ROA table has it; a stage that did not converge is a grey ×, not joined "
          "to the results.",
          "Per-stage error, basin and region-of-attraction shares of the curriculum")
