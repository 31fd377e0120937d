#!/usr/bin/env python3
"""Kill + resume test of `epinet sweep`: a sweep killed with SIGKILL once some runs have finished
(their records in the journal of .OUT.partial), then restarted with --resume, writes a runs.csv
byte-identical to an uninterrupted sweep, having redone only the runs that were not finished (the
manifest's "resumed" count). The killed run leaves the output directory as it was (here: absent),
and a rerun without --resume over it is refused. Resuming a finished sweep recomputes nothing
(its rows come from the set in --out); another command's set is neither resumed nor replaced. Finished runs of another grid are not taken, from an
unfinished run or from a finished set: changing the grid and resuming redoes everything.

Usage: sweep_resume_test.py EPINET [SEED]
"""
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

GRID = {"base": {"plant": "pointmass", "max_iter": 12}, "T_per_p": 2, "seeds": 3, "seed": 11,
        "axes": [{"n": [10, 12, 14]}]}


def records(journal):
    """The finished runs in a journal (its whole lines)."""
    try:
        with open(journal, "rb") as f:
            return f.read().count(b"\n")
    except OSError:
        return 0


def main():
    epinet = os.path.abspath(sys.argv[1])
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 5)
    work = tempfile.mkdtemp(prefix="epinet-sweep-resume-")
    failures = []
    try:
        grid = os.path.join(work, "grid.json")
        with open(grid, "w") as f:
            json.dump(GRID, f)
        common = [epinet, "sweep", grid, "--jobs", "1", "--quiet", "--no-plot"]
        # --dry-run: the count and an estimate, nothing written.
        before = sorted(os.listdir(work))
        r = subprocess.run([epinet, "sweep", grid, "--dry-run", "--out", os.path.join(work, "dry")],
                           capture_output=True, text=True)
        if r.returncode != 0 or "9 runs (3 points x 3 seeds)" not in r.stdout or sorted(os.listdir(work)) != before:
            failures.append(f"--dry-run: exit {r.returncode}, output {r.stdout!r}, wrote {set(os.listdir(work)) - set(before)}")
        ref = os.path.join(work, "ref")
        subprocess.run(common + ["--out", ref], check=True)
        ref_csv = open(os.path.join(ref, "runs.csv"), "rb").read()
        total = ref_csv.count(b"\n") - 1
        # --isolate (each run its own `epinet learn` process): the same runs.csv, and a peak RSS per run.
        iso = os.path.join(work, "iso")
        subprocess.run([epinet, "sweep", grid, "--jobs", "2", "--quiet", "--no-plot", "--out", iso, "--isolate"], check=True)
        if open(os.path.join(iso, "runs.csv"), "rb").read() != ref_csv:
            failures.append("--isolate gives another runs.csv than the in-process runs")
        rss = [line.split(",")[-1] for line in open(os.path.join(iso, "timing.csv")).read().split("\n")[1:] if line]
        if len(rss) != total or not all(v.isdigit() and int(v) > 1000 for v in rss):
            failures.append(f"--isolate: peak_rss_kb column {rss}")
        partial = os.path.join(work, ".out.partial")
        journal = os.path.join(partial, "journal.jsonl")
        out = os.path.join(work, "out")
        for trial in range(2):
            shutil.rmtree(out, ignore_errors=True)
            shutil.rmtree(partial, ignore_errors=True)
            p = subprocess.Popen(common + ["--out", out], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            want = rng.randint(1, total - 2)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 60 and p.poll() is None:
                if records(journal) >= want:
                    break
                time.sleep(0.005)
            if p.poll() is not None:
                failures.append(f"trial {trial}: the sweep finished before it could be killed")
                continue
            p.send_signal(signal.SIGKILL)
            p.wait()
            done = records(journal)
            if os.path.exists(out):
                failures.append(f"trial {trial}: the killed sweep left {out} behind")
            r = subprocess.run(common + ["--out", out], capture_output=True, text=True)
            if r.returncode != 2 or "--resume" not in r.stderr or records(journal) != done:
                failures.append(f"trial {trial}: a rerun without --resume over the unfinished sweep: exit "
                                f"{r.returncode}, {r.stderr.strip()!r}")
            r = subprocess.run(common + ["--out", out, "--resume"], capture_output=True, text=True)
            if r.returncode != 0:
                failures.append(f"trial {trial}: --resume exited {r.returncode}: {r.stderr.strip()}")
                continue
            got = open(os.path.join(out, "runs.csv"), "rb").read()
            resumed = json.load(open(os.path.join(out, "manifest.json")))["resumed"]
            if got != ref_csv:
                failures.append(f"trial {trial}: runs.csv after kill + resume differs from the uninterrupted run")
            if resumed != done or not 0 < resumed < total:
                failures.append(f"trial {trial}: {resumed} runs resumed, {done} were finished when killed (of {total})")
            if os.path.exists(partial):
                failures.append(f"trial {trial}: {partial} was not removed after the set was committed")
            print(f"trial {trial}: killed after {done}/{total} runs; --resume redid {total - resumed}; runs.csv identical")

        # --resume on the finished set: nothing recomputed, the same runs.csv (and timing.csv: the
        # rows are taken over, not re-measured).
        timing = open(os.path.join(out, "timing.csv"), "rb").read()
        r = subprocess.run(common + ["--out", out, "--resume"], capture_output=True, text=True)
        m = json.load(open(os.path.join(out, "manifest.json")))
        if (r.returncode != 0 or m["resumed"] != total or open(os.path.join(out, "runs.csv"), "rb").read() != ref_csv
                or open(os.path.join(out, "timing.csv"), "rb").read() != timing):
            failures.append(f"--resume of a finished set: exit {r.returncode}, {m['resumed']} of {total} taken")

        # Finished runs of another grid (max_iter changed) are not reused.
        shutil.rmtree(out, ignore_errors=True)
        subprocess.run(common + ["--out", out, "--shard", "1/1"], check=True)
        other = dict(GRID, base={"plant": "pointmass", "max_iter": 13})
        with open(grid, "w") as f:
            json.dump(other, f)
        # A sweep into a directory that holds one is refused without --resume or --force (exit 2,
        # the set untouched); --force replaces it.
        before = open(os.path.join(out, "runs.csv"), "rb").read()
        r = subprocess.run(common + ["--out", out], capture_output=True, text=True)
        if r.returncode != 2 or "--force" not in r.stderr or open(os.path.join(out, "runs.csv"), "rb").read() != before:
            failures.append(f"a sweep into an existing set without --resume/--force: exit {r.returncode}, {r.stderr.strip()!r}")
        p = subprocess.Popen(common + ["--out", out, "--force"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0 = time.monotonic()
        while p.poll() is None and time.monotonic() - t0 < 60:
            if records(journal) >= 2:
                break
            time.sleep(0.005)
        p.send_signal(signal.SIGKILL)
        p.wait()
        with open(grid, "w") as f:
            json.dump(GRID, f)
        # The set in --out is still the finished one of GRID (the --force run was killed before
        # it replaced it): its rows are taken, the other grid's unfinished records rejected.
        subprocess.run(common + ["--out", out, "--resume"], check=True)
        m = json.load(open(os.path.join(out, "manifest.json")))
        if m["resumed"] != total or m["resume_rejected"] < 2:
            failures.append(f"runs of another grid's unfinished run: {m['resumed']} taken (want {total}, from the finished set), "
                            f"{m['resume_rejected']} rejected by --resume")
        if open(os.path.join(out, "runs.csv"), "rb").read() != ref_csv:
            failures.append("runs.csv after resuming over another grid's unfinished run differs")
        # A finished set of another grid is not taken either: everything is redone.
        with open(grid, "w") as f:
            json.dump(other, f)
        subprocess.run(common + ["--out", out, "--force"], check=True)
        with open(grid, "w") as f:
            json.dump(GRID, f)
        subprocess.run(common + ["--out", out, "--resume"], check=True)
        m = json.load(open(os.path.join(out, "manifest.json")))
        if m["resumed"] != 0 or open(os.path.join(out, "runs.csv"), "rb").read() != ref_csv:
            failures.append(f"resuming over a finished set of another grid: {m['resumed']} runs taken (want 0)")
        # A directory holding another command's set (a reproduce set) is neither resumed nor
        # replaced: exit 2, one line, the set untouched.
        foreign = os.path.join(work, "foreign")
        os.makedirs(foreign)
        manifest = json.dumps({"runs_total": 14, "experiments": ["threshold"], "tables": []})
        with open(os.path.join(foreign, "manifest.json"), "w") as f:
            f.write(manifest)
        for flag in ("--resume", "--force"):
            r = subprocess.run(common + ["--out", foreign, flag], capture_output=True, text=True)
            if (r.returncode != 2 or "holds no epinet sweep set" not in r.stderr or len(r.stderr.strip().splitlines()) != 1
                    or sorted(os.listdir(foreign)) != ["manifest.json"]
                    or any(n.startswith(".foreign.") for n in os.listdir(work))
                    or open(os.path.join(foreign, "manifest.json")).read() != manifest):
                failures.append(f"sweep {flag} over a reproduce set: exit {r.returncode}, {r.stderr.strip()!r}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
