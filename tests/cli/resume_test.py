#!/usr/bin/env python3
"""Resume test: `epinet reproduce` killed (SIGKILL) midway, twice, and continued with `--resume`
ends with the same bytes as an uninterrupted run: every CSV and the journal, and the manifest
but for the fields of one invocation (wall_s, runs_resumed, mujoco_warnings). Also: an
unfinished run is not silently discarded, a finished set is not silently replaced, `--resume`
of a finished set computes nothing and leaves no stale file beside it, `--force` replaces it.

The kills fall at seeded random points of the journal (after a given number of finished runs),
so each one interrupts the run for certain, at a point that is known.

Usage: resume_test.py EPINET [SEED]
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

INVOCATION_FIELDS = ("wall_s", "runs_resumed", "mujoco_warnings")


def files(root):
    out = {}
    for dirpath, _, names in os.walk(root):
        for n in names:
            p = os.path.join(dirpath, n)
            out[os.path.relpath(p, root)] = open(p, "rb").read()
    return out


def manifest(blob):
    m = json.loads(blob)
    for k in INVOCATION_FIELDS:
        m.pop(k, None)
    return m


def lines(path):
    try:
        with open(path, "rb") as f:
            return f.read().count(b"\n")
    except OSError:
        return 0


def main():
    epinet = os.path.abspath(sys.argv[1])
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 5)
    data = os.environ.get("EPINET_DATA_DIR") or os.path.join(os.path.dirname(epinet), "share", "epinet")
    env = dict(os.environ, EPINET_DATA_DIR=os.path.realpath(data))
    work = tempfile.mkdtemp(prefix="epinet-resume-")
    args = [epinet, "reproduce", "--quick", "--only", "discount,exploration", "--backends", "linear",
            "--no-report", "--jobs", "2", "--quiet"]
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print("FAIL " + what)

    def run(extra, out):
        return subprocess.run(args + extra + ["--out", out], env=env, capture_output=True, text=True)

    def killed_at(extra, out, after):
        """Starts a run and kills it once its journal holds `after` records."""
        journal = os.path.join(os.path.dirname(out), "." + os.path.basename(out) + ".partial", "journal.jsonl")
        p = subprocess.Popen(args + extra + ["--out", out], env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        while p.poll() is None and lines(journal) < after:
            time.sleep(0.005)
        p.send_signal(signal.SIGKILL)
        p.wait()
        return p.returncode, lines(journal)

    try:
        ref, out = os.path.join(work, "ref"), os.path.join(work, "out")
        t0 = time.monotonic()
        r = run([], ref)
        check(r.returncode == 0, f"uninterrupted run failed: {r.stderr.strip()}")
        reference = files(ref)
        total = lines(os.path.join(ref, "journal.jsonl"))
        check(total >= 20, f"journal of the uninterrupted run has {total} records")

        rc, n1 = killed_at([], out, rng.randint(2, total // 2))
        check(rc == -signal.SIGKILL and n1 < total, f"first run was not killed midway (rc {rc}, {n1}/{total} records)")
        check(not os.path.exists(out), "a killed first run left a (partial) set in --out")
        r = run([], out)
        check(r.returncode == 2 and "--resume" in r.stderr and len(r.stderr.strip().splitlines()) == 1,
              f"a rerun without --resume over an unfinished run: exit {r.returncode}, {r.stderr.strip()!r}")
        # The resumed run appends to the same journal: kill it after a few more records.
        rc, n2 = killed_at(["--resume"], out, n1 + rng.randint(2, max(2, (total - n1) // 2)))
        check(rc == -signal.SIGKILL and not os.path.exists(out),
              f"resumed run was not killed midway (rc {rc}, {n2} records)")
        r = run(["--resume"], out)
        check(r.returncode == 0, f"second resume failed: {r.stderr.strip()}")
        got = files(out)
        check(set(got) == set(reference), f"files differ: {sorted(set(got) ^ set(reference))}")
        for name, blob in reference.items():
            if name not in got:
                continue
            if name == "manifest.json":
                check(manifest(got[name]) == manifest(blob), "manifest.json differs beyond the invocation fields")
            else:
                check(got[name] == blob, f"{name} differs from the uninterrupted run")
        resumed = json.loads(got.get("manifest.json", b"{}")).get("runs_resumed", 0)
        check(0 < resumed < total, f"the last run resumed {resumed} of {total} runs")

        # A finished set: refused without a flag; --resume computes nothing, removes a stale file.
        r = run([], out)
        check(r.returncode == 2 and "--force" in r.stderr, f"rerun over a finished set: exit {r.returncode}")
        with open(os.path.join(out, "fig_stale.png"), "wb") as f:
            f.write(b"from an earlier run")
        r = run(["--resume"], out)
        got = files(out)
        check(r.returncode == 0 and json.loads(got["manifest.json"])["runs_resumed"] == total,
              "--resume of a finished set recomputed runs")
        check("fig_stale.png" not in got, "--resume left a stale file beside the set")
        check(all(got[n] == b for n, b in reference.items() if n != "manifest.json"), "--resume changed the set")
        # --force replaces it with another plan: nothing of the old one stays.
        with open(os.path.join(out, "fig_stale.png"), "wb") as f:
            f.write(b"from an earlier run")
        r = subprocess.run([epinet, "reproduce", "--quick", "--only", "lesion_timing", "--backends", "linear",
                            "--no-report", "--jobs", "2", "--quiet", "--force", "--out", out], env=env,
                           capture_output=True, text=True)
        got = files(out)
        check(r.returncode == 0 and sorted(got) == ["journal.jsonl", "lesion_timing.csv", "lesion_trajectories.csv",
                                                    "manifest.json"], f"--force left {sorted(got)}")
        print(f"resume test: {total} runs, killed after {n1} and {n2} records, resumed {resumed}; "
              f"{time.monotonic() - t0:.1f} s; {len(failures)} failure(s)")
        return 1 if failures else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
