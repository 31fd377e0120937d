#!/usr/bin/python3
"""Mutation runner: does the test suite notice small, plausible bugs?

Each mutant in mutants.json is one exact source edit ({"id", "file", "find", "replace", "layer",
"why"}; "equivalent": "reason" marks one with no observable difference, left out of the score).
The runner clones the repository's committed HEAD into a scratch directory, builds it (Release,
Ninja, ccache when present, no benchmarks), checks that the unmodified suite passes, and then for
each mutant: checks that `find` occurs exactly once in `file` (else "stale": the source moved on),
applies the edit, rebuilds incrementally ("stillborn" when that fails), runs
`ctest --stop-on-failure` (a test over the per-test timeout counts as a kill by timeout), records
whether a test failed and which, and restores the file.

    /usr/bin/python3 tests/mutation/run.py                 # every mutant
    /usr/bin/python3 tests/mutation/run.py --only a,b      # some
    /usr/bin/python3 tests/mutation/run.py --list          # list them and check they apply

Score = killed / (mutants that are neither equivalent, stale nor stillborn). Standard library
only; no shell is involved (every command is an argument list).
"""

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
KEYS = ("id", "file", "find", "replace", "layer", "why")


def log(msg):
    print(msg, flush=True)


def run(argv, cwd=None, timeout=None, env=None):
    """Runs argv; returns (returncode, combined output). returncode None = timed out."""
    try:
        p = subprocess.run(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           timeout=timeout)
        return p.returncode, p.stdout.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode("utf-8", "replace") if e.stdout else ""
        return None, out


def load_mutants(path):
    with open(path, encoding="utf-8") as f:
        mutants = json.load(f)
    seen = set()
    for m in mutants:
        missing = [k for k in KEYS if k not in m]
        if missing:
            sys.exit("mutants.json: mutant %r lacks %s" % (m.get("id"), ", ".join(missing)))
        if m["id"] in seen:
            sys.exit("mutants.json: duplicate id %r" % m["id"])
        if m["find"] == m["replace"]:
            sys.exit("mutants.json: mutant %r does not change anything" % m["id"])
        seen.add(m["id"])
    return mutants


def occurrences(root, m):
    path = os.path.join(root, m["file"])
    if not os.path.isfile(path):
        return -1
    with open(path, encoding="utf-8") as f:
        return f.read().count(m["find"])


def prepare_clone(repo, scratch):
    """A clone of repo's HEAD commit at scratch/src (reused and reset when it exists)."""
    rc, head = run(["git", "-C", repo, "rev-parse", "HEAD"])
    if rc != 0:
        sys.exit("not a git repository: " + repo)
    head = head.strip()
    src = os.path.join(scratch, "src")
    if os.path.isdir(os.path.join(src, ".git")):
        steps = [["git", "-C", src, "fetch", "--quiet", repo, head]]
    else:
        os.makedirs(scratch, exist_ok=True)
        steps = [["git", "clone", "--quiet", "--local", "--no-checkout", repo, src]]
    steps += [["git", "-C", src, "checkout", "--quiet", "--force", "--detach", head],
              ["git", "-C", src, "clean", "-fdxq", "-e", "/build/"]]
    for argv in steps:
        rc, out = run(argv)
        if rc != 0:
            sys.exit("failed: %s\n%s" % (" ".join(argv), out))
    return src, head


def configure_and_build(src, build, jobs):
    env = dict(os.environ)
    argv = ["cmake", "-S", src, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
            "-DEPINET_BUILD_BENCH=OFF", "-DEPINET_BUILD_TESTS=ON"]
    if shutil.which("ccache"):
        argv.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
    rc, out = run(argv, env=env)
    if rc != 0:
        sys.exit("configure failed:\n" + out[-4000:])
    return build_step(build, jobs)


def build_step(build, jobs, timeout=None):
    return run(["cmake", "--build", build, "-j", str(jobs)], timeout=timeout)


FAILED_LINE = re.compile(r"^\s*\d+ - (.*) \(([^()]*)\)\s*$")


def parse_failures(out):
    """[(test name, reason)] from ctest's 'The following tests FAILED' summary."""
    fails, on = [], False
    for line in out.splitlines():
        if line.startswith("The following tests FAILED"):
            on = True
            continue
        if on:
            m = FAILED_LINE.match(line)
            if m:
                name = m.group(1).split("  # GetParam()")[0].strip()
                fails.append((name, m.group(2)))
            elif line.strip():
                on = False
    return fails


class Schedule:
    """Runs the fastest tests first (and the latest killers before them), so that a killed
    mutant costs seconds: ctest runs the tests listed as failed in CTestCostData.txt first and
    the rest by decreasing recorded cost, so the runner writes inverted costs."""

    def __init__(self, build):
        self.path = os.path.join(build, "Testing", "Temporary", "CTestCostData.txt")
        self.costs = {}
        self.killers = []
        if os.path.isfile(self.path):
            with open(self.path, encoding="utf-8") as f:
                for line in f:
                    if line.strip() == "---":
                        break
                    parts = line.rsplit(" ", 2)
                    if len(parts) == 3:
                        try:
                            self.costs[parts[0]] = float(parts[2])
                        except ValueError:
                            pass

    def note_killer(self, name):
        if name in self.killers:
            self.killers.remove(name)
        self.killers.insert(0, name)
        del self.killers[4:]

    def write(self):
        if not self.costs:
            return
        with open(self.path, "w", encoding="utf-8") as f:
            for name, cost in self.costs.items():
                f.write("%s 1 %.6f\n" % (name, 1.0 / (cost + 0.01)))
            f.write("---\n")
            for name in self.killers:
                f.write(name + "\n")


def run_suite(build, jobs, per_test_timeout, stop_on_failure, exclude):
    argv = ["ctest", "--test-dir", build, "-j", str(jobs), "--timeout", str(per_test_timeout)]
    if stop_on_failure:
        argv.append("--stop-on-failure")
    if exclude:
        argv += ["-E", exclude]
    # Outer guard: a hang that escapes ctest's own timeout.
    return run(argv, timeout=per_test_timeout * 20 + 120)


def summarise(results, head, exclude, wall, path, final):
    counts = {}
    for r in results:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    scored = counts.get("killed", 0) + counts.get("survived", 0)
    score = counts.get("killed", 0) / scored if scored else None
    survivors = [r["id"] for r in results if r["status"] == "survived"]
    summary = {"head": head, "date": datetime.datetime.utcnow().isoformat() + "Z", "wall_s": round(wall, 1),
               "complete": final, "exclude": exclude, "counts": counts, "score": score,
               "survivors": survivors, "results": results}
    with open(path, "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=1)
    return counts, scored, score, survivors


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mutants", default=os.path.join(HERE, "mutants.json"))
    ap.add_argument("--scratch", default=os.path.join("/tmp", "epinet-mutation-" + str(os.getuid())),
                    help="scratch directory for the clone (SCRATCH/src) and its build (SCRATCH/src/build/mutation), "
                         "reused between runs; under ccache's base_dir it shares hits with other builds")
    ap.add_argument("--only", default="", help="comma-separated mutant ids")
    ap.add_argument("--list", action="store_true", help="list the mutants, check they apply, and stop")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=int, default=180, help="per-test timeout in seconds")
    ap.add_argument("--exclude", default="", help="ctest -E regex of tests to leave out (say so when reporting)")
    ap.add_argument("--json", default="", help="summary path (default SCRATCH/summary.json)")
    ap.add_argument("--skip-baseline", action="store_true",
                    help="trust an earlier baseline in SCRATCH (only when HEAD is unchanged)")
    args = ap.parse_args()

    rc, repo = run(["git", "-C", HERE, "rev-parse", "--show-toplevel"])
    if rc != 0:
        sys.exit("cannot find the repository of " + HERE)
    repo = repo.strip()
    mutants = load_mutants(args.mutants)
    if args.only:
        wanted = [w.strip() for w in args.only.split(",") if w.strip()]
        unknown = [w for w in wanted if w not in {m["id"] for m in mutants}]
        if unknown:
            sys.exit("unknown mutant id(s): " + ", ".join(unknown))
        by_id = {m["id"]: m for m in mutants}
        mutants = [by_id[w] for w in dict.fromkeys(wanted)]  # in the order given

    if args.list:
        bad = 0
        for m in mutants:
            k = occurrences(repo, m)
            state = "ok" if k == 1 else ("missing file" if k < 0 else "STALE (%d matches)" % k)
            bad += k != 1
            eq = "  [equivalent]" if m.get("equivalent") else ""
            log("%-28s %-12s %-44s %s%s" % (m["id"], m["layer"], m["file"], state, eq))
        log("%d mutants, %d stale (checked against the working tree)" % (len(mutants), bad))
        return 1 if bad else 0

    t_start = time.time()
    scratch = os.path.abspath(args.scratch)
    src, head = prepare_clone(repo, scratch)
    # SRC/build/mutation: the same relative layout as build/release, so that ccache (base_dir)
    # reuses the objects of a normal build of the same sources.
    build = os.path.join(src, "build", "mutation")
    log("HEAD %s cloned to %s; building in %s" % (head[:12], src, build))
    rc, out = configure_and_build(src, build, args.jobs)
    if rc != 0:
        sys.exit("the unmodified tree does not build:\n" + out[-4000:])
    stamp = os.path.join(scratch, "baseline-ok")
    baseline_ok = False
    if args.skip_baseline and os.path.isfile(stamp):
        with open(stamp, encoding="utf-8") as f:
            baseline_ok = f.read().strip() == head + " " + args.exclude
    if not baseline_ok:
        log("baseline: running the unmodified suite ...")
        t0 = time.time()
        rc, out = run_suite(build, args.jobs, args.timeout, False, args.exclude)
        if rc != 0:
            sys.exit("the unmodified suite fails; fix that first:\n" + out[-6000:])
        log("baseline passed in %.0f s" % (time.time() - t0))
        with open(stamp, "w", encoding="utf-8") as f:
            f.write(head + " " + args.exclude + "\n")
    schedule = Schedule(build)
    out_path = args.json or os.path.join(scratch, "summary.json")

    results = []
    for i, m in enumerate(mutants, 1):
        t0 = time.time()
        r = {"id": m["id"], "layer": m["layer"], "file": m["file"]}
        path = os.path.join(src, m["file"])
        k = occurrences(src, m)
        if m.get("equivalent"):
            r["status"], r["detail"] = "equivalent", m["equivalent"]
        elif k != 1:
            r["status"], r["detail"] = "stale", "find occurs %d times" % max(k, 0)
        else:
            with open(path, "rb") as f:
                original = f.read()
            try:
                with open(path, "wb") as f:
                    f.write(original.replace(m["find"].encode("utf-8"), m["replace"].encode("utf-8"), 1))
                brc, bout = build_step(build, args.jobs, timeout=1800)
                if brc != 0:
                    r["status"] = "stillborn"
                    err = [l for l in bout.splitlines() if "error" in l]
                    r["detail"] = (err[0] if err else bout.strip().splitlines()[-1:] or ["?"])[0][:200]
                else:
                    schedule.write()
                    trc, tout = run_suite(build, args.jobs, args.timeout, True, args.exclude)
                    fails = parse_failures(tout)
                    if trc == 0:
                        r["status"], r["detail"] = "survived", ""
                    else:
                        r["status"] = "killed"
                        if trc is None:
                            r["detail"] = "ctest hung (outer timeout)"
                        elif fails:
                            name, why = fails[0]
                            r["detail"] = name + ("" if why == "Failed" else " (%s)" % why)
                            schedule.note_killer(name)
                        else:
                            r["detail"] = "ctest exit %s" % trc
            finally:
                with open(path, "wb") as f:
                    f.write(original)
        r["seconds"] = round(time.time() - t0, 1)
        results.append(r)
        summarise(results, head, args.exclude, time.time() - t_start, out_path, False)  # kept if interrupted
        log("[%d/%d] %-28s %-10s %5.0f s  %s" % (i, len(mutants), m["id"], r["status"], r["seconds"],
                                               r.get("detail", "")))
    # Leave the build matching the restored tree.
    build_step(build, args.jobs)
    wall = time.time() - t_start
    counts, scored, score, survivors = summarise(results, head, args.exclude, wall, out_path, True)

    log("")
    log("%-28s %-12s %-10s %s" % ("mutant", "layer", "result", "killed by / detail"))
    for r in results:
        log("%-28s %-12s %-10s %s" % (r["id"], r["layer"], r["status"], r.get("detail", "")))
    log("")
    log("killed %d, survived %d, stillborn %d, stale %d, equivalent %d" % (
        counts.get("killed", 0), counts.get("survived", 0), counts.get("stillborn", 0),
        counts.get("stale", 0), counts.get("equivalent", 0)))
    log("score: %d / %d = %.1f %%" % (counts.get("killed", 0), scored, 100 * score if scored else float("nan")))
    log("survivors: " + (", ".join(survivors) if survivors else "none"))
    log("wall time %.0f s" % wall)
    log("summary: " + out_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
