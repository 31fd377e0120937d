"""Tests of scripts/report.py: the honesty helpers, its errors, deterministic output, and
report.html as headless Chromium renders it.

Run from the repository root:  /usr/bin/python3 -m pytest -q tests/report
The Chromium test skips (with the reason) only when no chromium binary is installed.
"""
import csv
import html.parser
import importlib
import json
import os
import re
import shutil
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCRIPTS = os.path.join(ROOT, "scripts")
REPORT = os.path.join(SCRIPTS, "report.py")
PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
sys.path.insert(0, SCRIPTS)
sys.path.insert(0, HERE)

lib = importlib.import_module("report_lib")
report = importlib.import_module("report")
make_fixture = importlib.import_module("make_fixture")


def run_report(d, timeout=120):
    return subprocess.run([PYTHON, REPORT, str(d)], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def fixture_dir(tmp_path_factory):
    """The fixture reported on once for all the tests that read its output."""
    d = tmp_path_factory.mktemp("reproduce")
    make_fixture.make(str(d))
    r = run_report(d)
    assert r.returncode == 0, r.stderr
    return d


# ---- honesty helpers -------------------------------------------------------------------------

def test_failed_run_is_excluded_from_the_range_and_counted():
    runs = [("converged", 8, 5.2e-4), ("fell", 1, 6.8)]
    s = lib.summarize_runs(runs)
    assert s.startswith("1/2 seeds converged in 8 episodes")
    assert "5.2e-04" in s
    assert "6.8" not in s and "≤ 6.8" not in s  # the fallen run's error is not a bound of the results
    assert "1 fell" in s and "excluded" in s


def test_failure_counts_by_status():
    assert lib.fmt_failures(["converged", "fell", "diverged", "fell", "rank_deficient", "max_iter"]) == \
        "2 fell, 1 diverged, 1 hit max_iter, 1 rank-deficient"
    assert lib.fmt_failures(["converged", "converged"]) == ""


def test_degenerate_range_is_one_value():
    assert lib.fmt_episodes([6, 6]) == "6 episodes"
    assert lib.fmt_episodes([6, 6, 8]) == "6–8 episodes"
    assert lib.fmt_episodes([1]) == "1 episode"
    assert lib.fmt_range([1.9e-14, 1.9e-14], ".1e") == "1.9e-14"
    assert lib.fmt_range([]) == "–"
    assert "6-6" not in lib.summarize_runs([("converged", 6, 1e-13), ("converged", 6, 2e-13)])


def test_censored_basin_prints_at_least():
    assert lib.fmt_censored(60.0, 60.0, "g", "°") == "≥ 60°"
    assert lib.fmt_censored(14.5, 60.0, "g", "°") == "14.5°"
    assert lib.fmt_censored_range([60.0, 60.0], 60.0, "g", "°") == "≥ 60°"
    assert lib.fmt_censored_range([14.0, 60.0], 60.0, "g", "°") == "14° – ≥ 60°"
    assert lib.fmt_censored_range([14.0, 15.0], None, "g", "°") == "14–15°"
    # A basin that reaches the end of the grid is censored; one that stops before is not.
    assert lib.basin([(0, True), (30, True), (60, True)]) == (60, True)
    assert lib.basin([(0, True), (15, True), (16, False), (17, True)]) == (15, False)
    assert lib.basin([(0, False), (1, True)]) == (None, False)
    assert report.fmt_basin((60.0, True), 60.0) == "≥ 60°"
    assert report.fmt_basin((None, False), 60.0).startswith("none")


def test_status_cell_counts_failures():
    assert lib.status_cell_text(["converged", "converged"]) == "2/2"
    assert lib.status_cell_text(["rank_deficient", "rank_deficient"]) == "0/2\n2RD"
    assert lib.status_cell_text(["converged", "fell", "diverged"]) == "1/3\nF D"


def test_exploration_claim_does_not_contradict_itself():
    rows = [{"plant": "pointmass", "backend": "linear", "sigma2": s2, "seed": sd, "status": "converged",
             "W_rel_err": 1e-10} for s2 in (1e-8, 1.0) for sd in (1, 2)]
    (claim, measured, word, detail), = report.claims_exploration(rows, [], [])
    assert word == "not measured"
    assert "confirmed" not in detail
    noise = [{"plant": "pointmass", "backend": "linear", "sigma2": s2, "problem_seed": 1, "noise_seed": ns,
              "status": "converged" if not (s2 == 1.0 and ns == 3) else "fell", "W_rel_err": 1e-10}
             for s2 in (1e-8, 1.0) for ns in (1, 2, 3)]
    nw = [{"plant": "pointmass", "backend": "linear", "sigma2": r["sigma2"], "problem_seed": 1,
           "noise_seed": r["noise_seed"], "element": "W0_0", "value": 1.0 + r["noise_seed"] * r["sigma2"], "optimum": 1.0}
          for r in noise]
    (_, measured, word, detail), = report.claims_exploration(rows, noise, nw)
    assert word == "confirmed" and "grows" in detail
    assert "(1 failed run excluded)" in measured


def test_threshold_and_discount_verdicts_follow_the_data():
    thr = [{"plant": "pointmass", "n": n, "p": (4 + 2 * n) * (5 + 2 * n) // 2, "T_minus_p": off,
            "status": "converged" if off == 0 else "rank_deficient"} for n in (2, 4) for off in (-1, 0)]
    (_, measured, word, _), = report.claims_threshold(thr)
    assert word == "confirmed" and "2 rank-deficient" in measured
    thr[1]["status"] = "max_iter"
    (_, _, word, detail), = report.claims_threshold(thr)
    assert word == "partly" and "1 run at T = p failed" in detail
    disc = [{"plant": "cartpole", "backend": "linear", "gamma": g, "W_star_task_success": int(g > 0.5)}
            for g in (0.3, 0.5, 0.9)]
    (_, _, word, detail), = report.claims_discount(disc)
    assert word == "confirmed" and "γ ≤ 0.5" in detail


# ---- input errors ----------------------------------------------------------------------------

def _copy_fixture(tmp_path, tables=None):
    d = tmp_path / "in"
    make_fixture.make(str(d))
    return d


def _one_line_error(r, *needles):
    assert r.returncode != 0
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    for n in needles:
        assert n in lines[0], lines[0]


def test_time_row_says_what_it_measures():
    # wall_s is the runs' compute time, measured before the report (and the demo's videos): the
    # row must not call it the command's wall time.
    label = lambda m: [k for k, _ in report.meta_rows(m) if "time" in k]
    assert label({"wall_s": 0.6, "command": "demo"}) == [
        "learning time (the runs; the report and videos take the rest of the demo)"]
    assert label({"wall_s": 3.0}) == ["compute time of the runs (before the report)"]
    assert "12 runs taken from the journal" in label({"wall_s": 3.0, "runs_resumed": 12})[0]
    assert not any(k == "wall time" for k, _ in report.meta_rows({"wall_s": 1.0}))


def test_missing_csv_is_an_error_naming_it(tmp_path):
    d = _copy_fixture(tmp_path)
    os.remove(d / "convergence.csv")
    _one_line_error(run_report(d), "convergence.csv", "missing")


def test_empty_csv_is_an_error_naming_it(tmp_path):
    d = _copy_fixture(tmp_path)
    (d / "gap.csv").write_text("")
    _one_line_error(run_report(d), "gap.csv", "empty")
    (d / "gap.csv").write_text("run,controller,plant,theta0_deg,success,max_abs_theta_deg,cost\n")
    _one_line_error(run_report(d), "gap.csv", "no rows")


def test_malformed_csv_is_an_error_naming_it(tmp_path):
    d = _copy_fixture(tmp_path)
    p = d / "exploration.csv"
    rows = p.read_text().splitlines()
    rows[2] = rows[2].replace("converged", "converged,extra", 1)
    p.write_text("\n".join(rows) + "\n")
    _one_line_error(run_report(d), "exploration.csv:3", "malformed")
    d2 = _copy_fixture(tmp_path / "b")
    p = d2 / "threshold.csv"
    with open(p, newline="") as f:
        rows = list(csv.reader(f))
    rows[1][rows[0].index("n")] = "two"
    with open(p, "w", newline="") as f:
        csv.writer(f).writerows(rows)
    _one_line_error(run_report(d2), "threshold.csv", "column n")
    d3 = _copy_fixture(tmp_path / "c")
    (d3 / "discount.csv").write_text("run,plant\n1,pointmass\n")
    _one_line_error(run_report(d3), "discount.csv", "missing column")


def test_missing_or_malformed_manifest_is_an_error(tmp_path):
    _one_line_error(run_report(tmp_path), "manifest.json")
    (tmp_path / "manifest.json").write_text("{not json")
    _one_line_error(run_report(tmp_path), "manifest.json", "malformed")


def test_table_without_schema_is_an_error_naming_the_manifest(tmp_path):
    # The columns and their types come from the manifest alone ("schema"), never from the script.
    d = _copy_fixture(tmp_path)
    m = json.loads((d / "manifest.json").read_text())
    del m["schema"]["threshold"]
    (d / "manifest.json").write_text(json.dumps(m))
    _one_line_error(run_report(d), "manifest.json", "no schema for table 'threshold'")


def test_schema_types_decide_how_cells_are_read(tmp_path):
    # A column the manifest calls text is kept as text, whatever it looks like.
    d = _copy_fixture(tmp_path)
    m = json.loads((d / "manifest.json").read_text())
    m["schema"]["threshold"] = m["schema"]["threshold"].replace("n:int", "n:text")
    (d / "manifest.json").write_text(json.dumps(m))
    _, t = report.load(str(d))
    assert all(isinstance(r["n"], str) for r in t["threshold"])
    assert all(isinstance(r["p"], int) for r in t["threshold"])


# ---- outputs -----------------------------------------------------------------------------------

FIGS = ["fig_convergence", "fig_heatmaps", "fig_activity", "fig_trajectories", "fig_episode_length", "fig_discount",
        "fig_exploration", "fig_lesions", "fig_gap", "fig_roa", "fig_curriculum", "fig_samples"]


def test_figures_and_reports_are_written(fixture_dir):
    for f in FIGS:
        assert (fixture_dir / f"{f}.png").stat().st_size > 10000, f
        svg = (fixture_dir / f"{f}.svg").read_text()
        assert "<svg" in svg and "<dc:date>" not in svg, f
    md = (fixture_dir / "report.md").read_text()
    assert "6-6" not in md and "6–6" not in md
    assert "≥ 10°" in md  # the fixture's linear basins reach the end of the 0–10° grid
    claims = md[md.index("## Claims"):md.index("## Robustness")]
    assert "≤ 6.8" not in md and "6.8e+00" not in claims  # the fallen run's error bounds nothing


def test_rerun_is_byte_identical(tmp_path):
    d = tmp_path / "det"
    make_fixture.make(str(d))
    keep = ["convergence", "trajectories", "threshold"]  # a cheap subset: two figures
    import json
    m = json.loads((d / "manifest.json").read_text())
    m["tables"] = keep
    (d / "manifest.json").write_text(json.dumps(m))
    outs = []
    for _ in range(2):
        r = run_report(d)
        assert r.returncode == 0, r.stderr
        outs.append({f: (d / f).read_bytes() for f in sorted(os.listdir(d))
                     if f.startswith("fig_") or f.startswith("report.")})
    assert sorted(outs[0]) == sorted(outs[1])
    assert sorted(f for f in outs[0] if f.endswith(".svg")) == ["fig_convergence.svg", "fig_episode_length.svg",
                                                                "fig_trajectories.svg"]
    for f in outs[0]:
        assert outs[0][f] == outs[1][f], f"{f} differs between two runs"


def test_noise_data_are_used_when_present(tmp_path):
    d = tmp_path / "noise"
    make_fixture.make(str(d), noise=True)
    m, t = report.load(str(d))
    plt = report.style()
    F = report.Figures(plt, str(d))
    report.fig_exploration(F, t["exploration"], t["exploration_w"], t["exploration_noise"], t["exploration_noise_w"])
    (name, caption, alt), = F.items
    assert "one problem (same b)" in caption and "1 failed run left out" in caption
    claims = report.claims_exploration(t["exploration"], t["exploration_noise"], t["exploration_noise_w"])
    assert all("one problem" in c[1] for c in claims)


# ---- regions of attraction and the curriculum ------------------------------------------------

def _section(md, title="## Regions of attraction"):
    assert title in md
    rest = md[md.index(title):]
    return rest[:rest.index("\n## ", 1)]


def _table_row(text, first):
    row, = [ln for ln in text.splitlines() if ln.startswith(f"| {first} |")]
    return [c.strip() for c in row.strip("|").split("|")]


def test_roa_table_gives_each_controllers_numbers(fixture_dir):
    sec = _section((fixture_dir / "report.md").read_text())
    # W*: 5/25 return on MuJoCo, 21/25 on the linearisation; basin 20 deg on MuJoCo, the grid's
    # end (40) on the linearisation; Lyapunov 4 % of the slice, 20 % of the basin; no learned H.
    assert _table_row(sec, "W_star_mujoco") == ["W_star_mujoco", "20.0 %", "84.0 %", "20 deg", "≥ 40 deg",
                                                "4.0 % / 20.0 %", "not available", "0"]


def test_roa_certificate_with_a_point_that_did_not_return_is_flagged(fixture_dir):
    sec = _section((fixture_dir / "report.md").read_text())
    row = _table_row(sec, "learned_mujoco_curriculum")
    assert row[5:] == ["8.0 % / 15.4 %", "≥ 12.0 % / ≥ 23.1 %", "**1 in learned H (model-free): a bug**"]
    assert "Warning: the certificate of learned_mujoco_curriculum contains grid points that did not return" in sec


def test_curriculum_failed_stage_has_no_result(fixture_dir):
    sec = _section((fixture_dir / "report.md").read_text())
    assert _table_row(sec, "3")[2:] == ["fell", "1", "500", "– (failed; last iterate 6.8e+00)", "–", "–", "–", "failed"]
    assert _table_row(sec, "2")[5:9] == ["8.1e-03", "24°", "52.0 %", "12.0 %"]


def test_curriculum_sentence_compares_converged_stages_with_w_star(fixture_dir):
    sec = _section((fixture_dir / "report.md").read_text())
    # The fallen stage's 30° is not a result: the largest basin is stage 2's 24°, above W*'s 20°.
    assert "2 of 3 curriculum stages converged (stage 3 at θmax 10° fell" in sec
    assert "the largest basin along θ at θ̇ = 0 is 24° (stage 2, θmax 5°)" in sec
    assert "1 of 2 converged stages has a larger basin on MuJoCo than W*_MuJoCo (20°" in sec
    assert "30°" not in sec


def test_curriculum_sentence_without_a_larger_basin():
    cur = [{"stage": 1, "theta0_max_deg": 2.0, "status": "converged", "W_rel_err": 1e-3, "basin_deg": 12.0,
            "returned_fraction": 0.2}]

    class Data:
        controllers = ["W_star_mujoco"]
        axes = {"x": {"unit": "deg", "name": "qpos:hinge"}}

        def basin_x(self, c, plant="mujoco"):
            return 14.0

        def returned_fraction(self, c, plant):
            return 0.3

    s = report.roa_lib.curriculum_sentence(cur, Data())
    assert "no stage reaches W*_MuJoCo's basin on MuJoCo (14°)" in s and "larger basin" not in s
    assert "W*_MuJoCo is not in this directory's ROA table" in report.roa_lib.curriculum_sentence(cur, None)


def test_without_roa_tables_the_section_is_absent(tmp_path):
    d = tmp_path / "old"
    make_fixture.make(str(d), roa=False)
    m = json.loads((d / "manifest.json").read_text())
    m["tables"] = [n for n in m["tables"] if n in ("convergence", "threshold")]  # cheap: one figure
    (d / "manifest.json").write_text(json.dumps(m))
    r = run_report(d)
    assert r.returncode == 0, r.stderr
    md = (d / "report.md").read_text()
    assert "Regions of attraction" not in md and "urriculum" not in md
    assert not (d / "fig_roa.png").exists() and not (d / "fig_curriculum.png").exists()


def test_unknown_outcome_in_roa_table_is_an_error_naming_it(tmp_path):
    d = _copy_fixture(tmp_path)
    p = d / "roa.csv"
    p.write_text(p.read_text().replace(",stayed,", ",wobbled,", 1))
    _one_line_error(run_report(d), "roa.csv", "wobbled")


# ---- report.html in Chromium -------------------------------------------------------------------

CHECK = """
<img id="test-control" alt="control" src="data:image/png;base64,AAAA">
<script>
window.addEventListener("load", function () {
  var imgs = document.querySelectorAll("main img"), bad = [];
  for (var i = 0; i < imgs.length; i++)
    if (!(imgs[i].complete && imgs[i].naturalWidth > 0)) bad.push(imgs[i].alt);
  var c = document.getElementById("test-control");
  var d = document.createElement("div");
  d.id = "test-verdict";
  d.hidden = true;
  d.textContent = "images=" + imgs.length + " broken=" + bad.length + " control=" +
      (c.naturalWidth > 0 ? "decoded" : "broken");
  document.body.appendChild(d);
  console.log("EPINET-SENTINEL " + d.textContent);
});
</script>
"""


class _Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.loads, self.ids, self.anchors, self.scripts = [], [], set(), [], 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.imgs.append(a)
        if tag == "script":
            self.scripts += 1
        if tag in ("link", "script", "iframe", "embed", "object", "source", "video", "audio") and \
                (a.get("src") or a.get("href")):
            self.loads.append((tag, a.get("src") or a.get("href")))
        if tag == "a" and a.get("href", "").startswith("#"):
            self.anchors.append(a["href"][1:])


def _claims_from_md(md):
    rows = []
    in_claims = False
    for ln in md.splitlines():
        if ln.startswith("| paper says |"):
            in_claims = True
            continue
        if in_claims:
            if not ln.startswith("|"):
                break
            if ln.startswith("|---"):
                continue
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", ln)[1:-1]]
            rows.append(cells)
    return rows


def test_report_html_in_chromium(fixture_dir, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        pytest.skip("chromium is not installed (Debian: apt-get install chromium): report.html not rendered")
    page = (fixture_dir / "report.html").read_text()
    refs = _Refs()
    refs.feed(page)
    # Self-contained: no script, no loaded resource, every image inline with alt text, the
    # contents list pointing at ids of the page.
    assert refs.scripts == 0 and refs.loads == []
    assert len(refs.imgs) == len(FIGS)
    assert all(i["src"].startswith("data:image/png;base64,") and i.get("alt", "").strip() for i in refs.imgs)
    assert 'aria-label="Contents"' in page
    assert refs.anchors and all(a in refs.ids for a in refs.anchors)
    assert "0.0-fixture" in page and "0123456789abcdef" in page

    test_page = fixture_dir / "report_test.html"  # a test copy; report.html itself stays script-free
    test_page.write_text(page.replace("</body>", CHECK + "</body>"))
    try:
        r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                            f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1280,4000",
                            "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000", "--dump-dom",
                            test_page.as_uri()], capture_output=True, text=True, timeout=90)
    finally:
        test_page.unlink()
    dom = r.stdout
    m = re.search(r'id="test-verdict"[^>]*>([^<]*)<', dom)
    assert m, f"the check did not run (rc {r.returncode}): {r.stderr[-2000:]}"
    assert m.group(1) == f"images={len(FIGS)} broken=0 control=broken", m.group(1)
    console = [ln for ln in r.stderr.splitlines() if ":CONSOLE" in ln]
    assert any("EPINET-SENTINEL" in ln for ln in console), "console messages are not captured"
    others = [ln for ln in console if "EPINET-SENTINEL" not in ln]
    assert others == [], others

    # Every claim row of report.md is a row of the rendered page, with its verdict.
    md_claims = _claims_from_md((fixture_dir / "report.md").read_text())
    assert len(md_claims) >= 15
    text = re.sub(r"\s+", " ", html.unescape(re.sub(r"<[^>]+>", " ", dom)))
    assert dom.count('<tr class="claim">') == len(md_claims)
    for claim, measured, verdict in md_claims:
        assert claim in text, claim
        assert measured.replace("\\|", "|") in text, measured
        assert verdict.split("**")[1] in text
    # Failed runs are counted in the text, and the censored basin is a bound.
    assert "1/2 seeds converged in 6 episodes" in text and "1 fell" in text
    assert "1 hit max_iter at T ≥ p (excluded)" in text
    assert "4 fell at T ≥ p" in text
    assert "(1 diverged)" in text
    assert "≥ 10°" in text
    assert "1 failed run left out: cart-pole (mujoco)" in text  # the heatmap's caption


def test_convergence_verdict_names_its_seeds_and_every_departure():
    # A claim row says how many seeds it rests on and every setting the runs used that is not
    # the paper's (epinet demo and reproduce record them in the manifest's "departures").
    conv = [{"plant": "cartpole", "backend": "mujoco", "seed": s, "k": 3, "W_rel_err": 2e-3,
             "status": "converged"} for s in (1, 2, 3)]
    manifest = {"theta0_max_deg": {"cartpole,mujoco": 2.0},
                "departures": {"cartpole,mujoco": {"W0": "paper", "tol": 0.001, "theta0_max": 2.0}}}
    [(_, _, word, detail)] = report.claims_convergence(conv, {}, manifest)
    assert word == "confirmed approximately"
    assert "on 3 seeds" in detail
    assert "settings other than the paper's: W0 \"paper\", theta0_max 2, tol 0.001" in detail
    [(_, _, _, plain)] = report.claims_convergence(conv[:1], {}, {})
    assert plain.endswith("on 1 seed") and "other than the paper's" not in plain
