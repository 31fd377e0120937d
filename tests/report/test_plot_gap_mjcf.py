"""scripts/plot_gap.py on an `epinet gap --plant mjcf` directory (gap.csv + gap.json, no
trajectories): gap.png is drawn; a malformed gap.csv is a one-line error, exit 1, nothing drawn."""
import json
import os
import subprocess
import sys

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "plot_gap.py")
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable


def write_dir(d, header="delta_deg,plant,returned,final_rel,max_abs_dev_deg,limit_steps"):
    d.mkdir()
    (d / "gap.json").write_text(json.dumps({"unit": "deg", "joint": "hinge", "model": "m.xml",
                                            "basin": {"mujoco": 2.0, "linearised": 3.0}}))
    rows = [header]
    for k in range(1, 5):
        rows.append("%d,mujoco,%d,1e-9,%g,0" % (k, k <= 2, k * 1.5 if k <= 3 else float("inf")))
        rows.append("%d,linearised,%d,1e-9,%g,0" % (k, k <= 3, k * 1.4))
    (d / "gap.csv").write_text("\n".join(rows) + "\n")


def test_mjcf_gap_figure_is_drawn(tmp_path):
    d = tmp_path / "gap"
    write_dir(d)
    r = subprocess.run([PY, SCRIPT, str(d)], capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    png = d / "gap.png"
    assert png.exists() and png.stat().st_size > 20000
    assert (d / "gap.svg").exists()


def test_mjcf_gap_with_a_missing_column_is_one_line_exit_1(tmp_path):
    d = tmp_path / "gap"
    write_dir(d, header="delta_deg,plant,returned,final_rel,limit_steps")
    r = subprocess.run([PY, SCRIPT, str(d)], capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 1
    assert r.stderr.count("\n") == 1 and "gap.csv" in r.stderr
    assert not (d / "gap.png").exists()
