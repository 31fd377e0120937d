#!/usr/bin/env python3
"""Kill test: `learn`, `render --frames` and `reproduce` killed with SIGKILL at random instants
(seeded) while replacing an earlier output set must leave either that old set or the complete
new one in the output directory, never a mix and never nothing.

The old and the new run differ in every file (another seed, frame size or shard), so each file
after a kill is classified as the old one or not; a whole set is all-old with the old names, or
none-old with the new names.

Usage: kill_test.py EPINET [SEED]
"""
import hashlib
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def digest(root):
    out = {}
    if not os.path.isdir(root):
        return None
    for dirpath, _, files in os.walk(root):
        for n in files:
            p = os.path.join(dirpath, n)
            out[os.path.relpath(p, root)] = hashlib.sha256(open(p, "rb").read()).hexdigest()
    return out


def main():
    epinet = os.path.abspath(sys.argv[1])
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 12)
    data = os.environ.get("EPINET_DATA_DIR") or os.path.join(os.path.dirname(epinet), "share", "epinet")
    env = dict(os.environ, EPINET_DATA_DIR=os.path.realpath(data))
    work = tempfile.mkdtemp(prefix="epinet-kill-")
    render = subprocess.run([epinet, "render", "--help"], capture_output=True).returncode == 0
    jobs = [
        ("learn", 12, ["learn", "--plant", "pointmass", "--quiet", "--seed", "1"],
         ["learn", "--plant", "pointmass", "--quiet", "--seed", "2"]),
        ("reproduce", 8, ["reproduce", "--quick", "--only", "threshold", "--backends", "linear", "--no-report",
                          "--jobs", "1", "--shard", "1/2"],
         ["reproduce", "--quick", "--only", "threshold", "--backends", "linear", "--no-report", "--jobs", "1",
          "--shard", "2/2", "--force"]),
    ]
    if render:
        common = ["render", "--plant", "pointmass", "--policy", os.path.join(work, "pol", "result.json"),
                  "--duration", "1", "--fps", "20", "--no-skybox", "--quiet"]
        jobs.append(("render", 8, common + ["--width", "64", "--height", "48"],
                     common + ["--width", "80", "--height", "60"]))
    failures, trials, outcomes = [], 0, {"old": 0, "new": 0}
    try:
        subprocess.run([epinet, "learn", "--plant", "pointmass", "--quiet", "--out", os.path.join(work, "pol")],
                       env=env, check=True)
        for name, count, old_args, new_args in jobs:
            flag = "--frames" if name == "render" else "--out"
            pristine, ref, out = (os.path.join(work, f"{name}-{k}") for k in ("pristine", "ref", "out"))
            subprocess.run([epinet] + old_args + [flag, pristine], env=env, check=True, cwd=work)
            t0 = time.monotonic()
            subprocess.run([epinet] + new_args + [flag, ref], env=env, check=True, cwd=work)
            duration = time.monotonic() - t0
            old, new = digest(pristine), digest(ref)
            assert old and new and not set(old.values()) & set(new.values()), f"{name}: old and new sets share a file"
            for _ in range(count):
                trials += 1
                shutil.rmtree(out, ignore_errors=True)
                shutil.copytree(pristine, out)
                p = subprocess.Popen([epinet] + new_args + [flag, out], env=env, cwd=work,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                # Half the kills anywhere in the run, half in its last part, where the files are
                # written and the set is moved into place.
                late = rng.random() < 0.5
                time.sleep(rng.uniform(0.6 * duration if late else 0.0, duration * 1.1))
                p.send_signal(signal.SIGKILL)
                p.wait()
                got = digest(out)
                if got is None:
                    failures.append(f"{name}: output directory missing after the kill")
                    continue
                olds = [f for f, h in got.items() if old.get(f) == h]
                if got == old:
                    outcomes["old"] += 1
                elif not olds and set(got) == set(new):
                    outcomes["new"] += 1
                else:
                    failures.append(f"{name}: mixed set: {len(olds)} old of {len(got)} files, names "
                                    f"{'new' if set(got) == set(new) else 'neither'}")
        print(f"kill trials: {trials}, old set kept {outcomes['old']}, new set whole {outcomes['new']}, "
              f"mixed or missing {len(failures)}")
        for f in failures:
            print("FAIL " + f)
        return 1 if failures else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
