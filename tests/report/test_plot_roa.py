"""scripts/plot_roa.py on a small synthetic `epinet roa` directory (5x5 grid, two controllers,
written here, no binary needed): roa.png and roa.svg are drawn, a rerun writes the same bytes, a
malformed roa.csv is a one-line error naming it, exit 1, nothing drawn; and the pieces of
scripts/roa_lib.py the figure rests on (the ellipse, the red line of a certificate that is wrong)."""
import importlib
import json
import math
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(HERE, "..", "..", "scripts")
SCRIPT = os.path.join(SCRIPTS, "plot_roa.py")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
sys.path.insert(0, SCRIPTS)
roa_lib = importlib.import_module("roa_lib")

HEADER = "controller,plant,ix,iy,x,y,outcome,time_to_return_s,limit_steps"
N = 5
X = [-40.0, -20.0, 0.0, 20.0, 40.0]
Y = [-200.0, -100.0, 0.0, 100.0, 200.0]
P = [[0.02, 0.001], [0.001, 0.0004]]


def outcome(c, plant, ix, iy):
    """A diamond of returns around the centre, larger on the linearisation; the second
    controller also has a start that diverged, one that stayed and one with a limit active."""
    r = abs(ix - 2) + abs(iy - 2)
    if plant == "linearised":
        return "returned" if r <= 3 else "fell"
    if c == "learned" and (ix, iy) == (0, 0):
        return "diverged"
    if c == "learned" and (ix, iy) == (4, 4):
        return "stayed"
    if c == "learned" and (ix, iy) == (4, 0):
        return "limit"
    return "returned" if r <= 1 + (c == "W_star_mujoco") else "fell"


def cert(source, inside_not_returned=0):
    return {"source": source, "available": True, "level": 1.0, "P_slice": P, "at_sampled_bound": False,
            "slice_fraction": 0.2, "basin_fraction": 0.5, "inside": 5, "inside_not_returned": inside_not_returned,
            "violations": 3, "samples_full": 100}


def write_dir(d, header=HEADER, bad_outcome=False, learned_bug=0):
    d.mkdir()
    rows = [header]
    counts = {}
    for c in ("W_star_mujoco", "learned"):
        for plant in ("mujoco", "linearised"):
            for iy in range(N):
                for ix in range(N):
                    o = outcome(c, plant, ix, iy)
                    if bad_outcome and (c, plant, ix, iy) == ("learned", "mujoco", 1, 1):
                        o = "wobbled"
                    counts.setdefault((c, plant), []).append(o)
                    t = "%g" % (0.5 + 0.4 * (abs(ix - 2) + abs(iy - 2))) if o == "returned" else "nan"
                    rows.append("%s,%s,%d,%d,%g,%g,%s,%s,%d" % (c, plant, ix, iy, X[ix], Y[iy], o, t, o == "limit"))
    (d / "roa.csv").write_text("\n".join(rows) + "\n")
    ctrls = {}
    for c in ("W_star_mujoco", "learned"):
        plants = {}
        for plant in ("mujoco", "linearised"):
            os_ = counts[(c, plant)]
            row0 = os_[2 * N + 2:3 * N]  # iy = 2 (y = 0), ix = 2..4
            basin = None
            for ix, o in zip(range(2, N), row0):
                if o != "returned":
                    break
                basin = X[ix]
            plants[plant] = {"counts": {o: os_.count(o) for o in set(os_)}, "returned_fraction": os_.count("returned") / 25,
                             "basin_area": 1.0, "basin_along_x_at_y0": basin}
        certs = {"lyapunov": cert("lyapunov")}
        if c == "learned":
            certs["learned_H"] = cert("learned_H", learned_bug)
        ctrls[c] = {"source": c, "plants": plants, "certificates": certs}
    info = {"axes": [{"name": "qpos:hinge", "unit": "deg", "lo": -40.0, "hi": 40.0, "index": 1},
                     {"name": "qvel:hinge", "unit": "deg/s", "lo": -200.0, "hi": 200.0, "index": 3}],
            "points": N, "controllers": ctrls}
    (d / "roa.json").write_text(json.dumps(info, indent=2))
    return d


def run(d):
    return subprocess.run([PY, SCRIPT, str(d)], capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})


def test_roa_figure_is_drawn(tmp_path):
    d = write_dir(tmp_path / "roa")
    r = run(d)
    assert r.returncode == 0, r.stderr
    assert (d / "roa.png").stat().st_size > 20000
    assert "<svg" in (d / "roa.svg").read_text()


def test_rerun_writes_the_same_bytes(tmp_path):
    d = write_dir(tmp_path / "roa")
    outs = []
    for _ in range(2):
        r = run(d)
        assert r.returncode == 0, r.stderr
        outs.append(((d / "roa.png").read_bytes(), (d / "roa.svg").read_bytes()))
    assert outs[0] == outs[1]


@pytest.mark.parametrize("kind", ["missing column", "bad outcome"])
def test_malformed_roa_csv_is_one_line_exit_1(tmp_path, kind):
    if kind == "missing column":
        d = write_dir(tmp_path / "roa", header=HEADER.replace("outcome,", "result,"))
    else:
        d = write_dir(tmp_path / "roa", bad_outcome=True)
    r = run(d)
    assert r.returncode == 1, r.stderr
    assert r.stderr.count("\n") == 1 and "roa.csv" in r.stderr
    assert ("wobbled" in r.stderr) == (kind == "bad outcome")
    assert not (d / "roa.png").exists() and not (d / "roa.svg").exists()


def test_missing_roa_json_is_one_line_exit_1(tmp_path):
    d = write_dir(tmp_path / "roa")
    os.remove(d / "roa.json")
    r = run(d)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "roa.json" in r.stderr
    assert not (d / "roa.png").exists()


def test_dir_is_read_as_written(tmp_path):
    data = roa_lib.from_roa_dir(str(write_dir(tmp_path / "roa")))
    assert data.controllers == ["W_star_mujoco", "learned"]
    assert data.axes["y"] == {"name": "qvel:hinge", "unit": "deg/s", "lo": -200.0, "hi": 200.0, "points": 5}
    assert data.grid[("learned", "mujoco")][(0, 0)][2] == "diverged"
    assert data.returned_fraction("W_star_mujoco", "mujoco") == pytest.approx(13 / 25)
    assert data.basin_x("W_star_mujoco") == 40.0 and data.basin_x("learned") == 20.0
    assert [c["source"] for c in data.certs["learned"]] == ["lyapunov", "learned_H"]


def test_ellipse_lies_on_the_level_set():
    xs, ys = roa_lib.ellipse_points(P, 2.0, n=37)
    q = [P[0][0] * x * x + 2 * P[0][1] * x * y + P[1][1] * y * y for x, y in zip(xs, ys)]
    assert max(abs(v - 2.0) for v in q) < 1e-9
    # Its extent along x is sqrt(level / (P/det)_xx-Schur): max x = sqrt(level * p_yy / det).
    det = P[0][0] * P[1][1] - P[0][1] ** 2
    assert max(xs) == pytest.approx(math.sqrt(2.0 * P[1][1] / det), rel=1e-3)


def test_indefinite_p_is_not_drawn():
    assert roa_lib.ellipse_points([[1.0, 2.0], [2.0, 1.0]], 1.0) is None
    assert roa_lib.ellipse_points(P, 0.0) is None


def test_a_certified_point_that_did_not_return_is_said_in_red(tmp_path):
    data = roa_lib.from_roa_dir(str(write_dir(tmp_path / "roa", learned_bug=2)))
    plt = roa_lib_style()
    fig = roa_lib.draw_roa(plt, data)
    red = [a.get_title() for a in fig.axes if a.title.get_color() == roa_lib.BUG_COLOR]
    plt.close(fig)
    assert len(red) == 1 and red[0].endswith("\nlearned H (model-free): 2 certified grid points did not return (a bug)")
    assert red[0].startswith("learned\n")


def test_no_red_line_without_a_bug(tmp_path):
    data = roa_lib.from_roa_dir(str(write_dir(tmp_path / "roa")))
    plt = roa_lib_style()
    fig = roa_lib.draw_roa(plt, data)
    red = [a.get_title() for a in fig.axes if a.title.get_color() == roa_lib.BUG_COLOR]
    plt.close(fig)
    assert red == []


def roa_lib_style():
    lib = importlib.import_module("report_lib")
    plt = lib.style()
    if plt is None:
        pytest.skip("matplotlib is not installed")
    return plt


def test_legend_gives_the_basin_censored_at_the_grids_end(tmp_path):
    # W* returns along the whole y = 0 row (to x = 40, the grid's end): a lower bound; the learned W to 20.
    data = roa_lib.from_roa_dir(str(write_dir(tmp_path / "roa")))
    plt = roa_lib_style()
    fig = roa_lib.draw_roa(plt, data)
    texts = [[t.get_text() for t in a.get_legend().get_texts()] for a in fig.axes[:2]]
    plt.close(fig)
    along = "basin along qpos:hinge at qvel:hinge = 0: "
    assert along + "0 to ≥ 40 deg" in texts[0]
    assert along + "0 to 20 deg" in texts[1]
