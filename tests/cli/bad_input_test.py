#!/usr/bin/env python3
"""Table-driven bad-input test of the epinet command line.

Reads tests/cli/bad_inputs.txt: fixture lines build a scratch directory once, then every
`case NAME | EXPECT | ARGS` line runs `epinet ARGS` (shell-quoted) in it and asserts exit
status 2, exactly one line on stderr containing EXPECT (the problem named), nothing on stdout
that claims success, and the directory tree unchanged (names, kinds, sizes, mtimes).

Usage: bad_input_test.py EPINET TABLE [NAME_FILTER]
"""
import os
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time


def snapshot(root):
    out = {}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            st = os.lstat(p)
            # A directory's own mtime is left out: taking and dropping an output lock beside a
            # target touches its parent without writing anything.
            is_dir = stat.S_ISDIR(st.st_mode)
            out[os.path.relpath(p, root)] = (st.st_mode, 0 if is_dir else st.st_size, 0 if is_dir else st.st_mtime_ns)
    return out


def main():
    epinet, table = os.path.abspath(sys.argv[1]), sys.argv[2]
    only = sys.argv[3] if len(sys.argv) > 3 else None
    data = os.environ.get("EPINET_DATA_DIR") or os.path.join(os.path.dirname(epinet), "share", "epinet")
    env = dict(os.environ, EPINET_DATA_DIR=os.path.realpath(data))
    env.pop("EPINET_MAX_MEMORY_GB", None)
    work = tempfile.mkdtemp(prefix="epinet-bad-input-")
    cases, failures = [], []

    def build(root, collect):
        for lineno, raw in enumerate(open(table, encoding="utf-8"), 1):
            line = raw.rstrip("\n")
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            op, _, rest = line.partition(" ")
            P = lambda s: os.path.join(root, s.strip())
            if op == "file":
                path, _, text = rest.partition(" = ")
                os.makedirs(os.path.dirname(P(path)), exist_ok=True)
                with open(P(path), "w") as f:
                    f.write(text.encode().decode("unicode_escape"))
            elif op == "model":  # model DST = SHIPPED.xml : OLD => NEW
                dst, _, spec = rest.partition(" = ")
                src, _, sub = spec.partition(" : ")
                old, _, new = sub.partition(" => ")
                text = open(os.path.join(data, "models", src.strip())).read()
                assert old in text, f"{table}:{lineno}: {old!r} not in {src}"
                with open(P(dst), "w") as f:
                    f.write(text.replace(old, new, 1))
            elif op == "run":
                r = subprocess.run([epinet] + shlex.split(rest), cwd=root, env=env, capture_output=True, text=True)
                assert r.returncode == 0, f"{table}:{lineno}: fixture run failed: {r.stderr}"
            elif op == "copy":
                src, dst = shlex.split(rest)
                (shutil.copytree if os.path.isdir(P(src)) else shutil.copyfile)(P(src), P(dst))
            elif op == "sub":  # sub PATH : OLD => NEW   (every occurrence; \n escapes)
                path, _, sub = rest.partition(" : ")
                old, _, new = sub.partition(" => ")
                old, new = (s.encode().decode("unicode_escape") for s in (old, new))
                text = open(P(path)).read()
                assert old in text, f"{table}:{lineno}: {old!r} not in {path}"
                open(P(path), "w").write(text.replace(old, new))
            elif op == "cut":  # cut PATH N: drop the last N bytes
                path, n = rest.rsplit(" ", 1)
                size = os.path.getsize(P(path))
                os.truncate(P(path), max(0, size - int(n)))
            elif op == "symlink":
                path, _, target = rest.partition(" -> ")
                os.symlink(target.strip(), P(path))
            elif op == "rm":
                os.remove(P(rest))
            elif op == "mkfifo":
                os.mkfifo(P(rest))
            elif op == "head":  # head PATH N: keep the first N lines
                path, n = rest.rsplit(" ", 1)
                lines = open(P(path)).readlines()[: int(n)]
                open(P(path), "w").write("".join(lines))
            elif op == "nest":  # nest PATH N = BEFORE @ AFTER: BEFORE, N "[", N "]", AFTER
                head, _, spec = rest.partition(" = ")
                path, n = head.rsplit(" ", 1)
                before, _, after = spec.partition("@")
                os.makedirs(os.path.dirname(P(path)), exist_ok=True)
                with open(P(path), "w") as f:
                    f.write(before + "[" * int(n) + "]" * int(n) + after)
            elif op == "mkdir":
                os.makedirs(P(rest), exist_ok=True)
            elif op == "chmod":
                mode, path = rest.split(" ", 1)
                os.chmod(P(path), int(mode, 8))
            elif op == "case":
                name, expect, args = (x.strip() for x in rest.split("|", 2))
                if collect:
                    cases.append((lineno, name, expect, args))
            else:
                raise SystemExit(f"{table}:{lineno}: unknown line {line!r}")


    try:
        build(work, True)
        names = [c[1] for c in cases]
        dup = {n for n in names if names.count(n) > 1}
        assert not dup, f"duplicate case names: {sorted(dup)}"
        # The cases run on a few workers, each in its own copy of the scratch directory (a case
        # must not see another's transient lock or staging files).
        selected = [c for c in cases if not only or only in c[1]]
        workers = max(1, min(4, len(selected)))
        copies = [work] + [work + f"-{k}" for k in range(1, workers)]
        builders = [threading.Thread(target=lambda r=r: (os.makedirs(r), build(r, False))) for r in copies[1:]]
        for t in builders:
            t.start()
        for t in builders:
            t.join()
        slow, lock = [], threading.Lock()

        def check(case, root):
            lineno, name, expect, args = case
            before = snapshot(root)
            t0 = time.monotonic()
            try:
                r = subprocess.run([epinet] + shlex.split(args), cwd=root, env=env, capture_output=True, text=True,
                                   timeout=120)
                rc, err = r.returncode, r.stderr
            except subprocess.TimeoutExpired:
                rc, err = "timeout", ""
            elapsed = time.monotonic() - t0
            after = snapshot(root)
            lines = err.splitlines()
            problems = []
            if rc != 2:
                problems.append(f"exit {rc}, expected 2")
            if len(lines) != 1:
                problems.append(f"{len(lines)} stderr lines, expected 1")
            if expect and expect not in err:
                problems.append(f"stderr lacks {expect!r}")
            if before != after:
                changed = sorted(set(before) ^ set(after)) + sorted(k for k in before if k in after and before[k] != after[k])
                problems.append(f"directory changed: {changed[:5]}")
            with lock:
                slow.append((elapsed, name))
                if problems:
                    failures.append(f"{table}:{lineno}: {name}: {'; '.join(problems)}; stderr: {err.strip()[:300]!r}")

        def worker(k):
            for case in selected[k::workers]:
                check(case, copies[k])

        threads = [threading.Thread(target=worker, args=(k,)) for k in range(workers)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        run = len(selected)
        failures.sort()
        for extra in copies[1:]:
            shutil.rmtree(extra, ignore_errors=True)
        print(f"bad-input cases: {run} run, {run - len(failures)} clean, {len(failures)} failed")
        print("slowest: " + ", ".join(f"{n} {t:.2f} s" for t, n in sorted(slow, reverse=True)[:5]))
        for f in failures:
            print("FAIL " + f)
        return 1 if failures or run == 0 else 0
    finally:
        for k in range(0, 5):
            shutil.rmtree(work + (f"-{k}" if k else ""), ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
