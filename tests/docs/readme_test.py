#!/usr/bin/env python3
"""The README's command-line reference and config-key table against the program itself, and
config.json as a fixed point.

* Every subcommand `epinet --help` lists has a `### \\`epinet NAME\\`` section under
  "## Command-line reference", and no other section is there.
* Every flag `epinet NAME --help` lists is a row of that section's table, and every flag of the
  table is one the program lists.
* The keys of the "## Config keys" table are exactly the keys the strict config parser accepts
  (its own list, from the error message for an unknown key).
* For every plant and backend, `config.json` written by `epinet learn` holds every key the parser
  knows, and fed back as `--config` gives the same `config.json`, byte for byte.

Usage: readme_test.py EPINET README MJCF_MODEL
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile


def section(text, title):
    m = re.search(r"(?m)^## " + re.escape(title) + r"\s*$", text)
    assert m, f"README has no '## {title}' section"
    end = re.search(r"(?m)^## ", text[m.end():])
    return text[m.end(): m.end() + end.start() if end else len(text)]


def help_flags(help_text):
    flags, in_options = set(), False
    for line in help_text.splitlines():
        if re.match(r"^(Options|Positionals):", line):
            in_options = True
            continue
        if in_options:
            m = re.match(r"^  (?:-\w,)?(--[\w-]+)", line)
            if m and m.group(1) != "--help":
                flags.add(m.group(1))
    return flags


def main():
    epinet, readme_path, mjcf_model = (os.path.abspath(a) for a in sys.argv[1:4])
    readme = open(readme_path, encoding="utf-8").read()
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print("FAIL " + what)

    run = lambda *a, **kw: subprocess.run([epinet, *a], capture_output=True, text=True, **kw)

    # --- the command-line reference -----------------------------------------------------------
    top = run("--help").stdout
    subs = set(re.findall(r"(?m)^  ([a-z][\w-]*)\s", top.split("Subcommands:", 1)[1]))
    ref = section(readme, "Command-line reference")
    parts = re.split(r"(?m)^### `epinet ([\w-]+)`\s*$", ref)
    documented = {parts[i]: parts[i + 1] for i in range(1, len(parts), 2)}
    check(subs == set(documented), f"subcommands: program {sorted(subs)}, README {sorted(documented)}")
    for sub in sorted(subs & set(documented)):
        program = help_flags(run(sub, "--help").stdout)
        table = set(re.findall(r"(?m)^\| `(--[\w-]+)`", documented[sub]))
        check(program - table == set(), f"epinet {sub}: flags missing from the README: {sorted(program - table)}")
        check(table - program == set(), f"epinet {sub}: README flags the program does not have: {sorted(table - program)}")

    # --- the config keys --------------------------------------------------------------------------
    work = tempfile.mkdtemp(prefix="epinet-readme-")
    try:
        bad = os.path.join(work, "bad.json")
        json.dump({"no_such_key_zz": 1}, open(bad, "w"))
        err = run("learn", "--config", bad, "--out", os.path.join(work, "never")).stderr
        m = re.search(r"\(known: ([^)]*)\)", err)
        check(m is not None, f"no key list in the parser's error: {err!r}")
        known = set(k.strip() for k in m.group(1).split(",")) if m else set()
        table_rows = re.findall(r"(?m)^\| (`[^|]*`) \|", section(readme, "Config keys"))
        in_table = set(k for cell in table_rows for k in re.findall(r"`([\w]+)`", cell))
        check(known - in_table == set(), f"config keys missing from the README table: {sorted(known - in_table)}")
        check(in_table - known == set(), f"README config keys the parser refuses: {sorted(in_table - known)}")

        # --- config.json: every key, and a fixed point ---------------------------------------
        cases = [("pointmass", "linear", []), ("pointmass", "mujoco", []), ("cartpole", "linear", []),
                 ("cartpole", "mujoco", []), ("mjcf", "mujoco", ["--model", mjcf_model])]
        for plant, backend, extra in cases:
            cfg = os.path.join(work, f"{plant}-{backend}.json")
            base = {"max_iter": 2} if plant == "mjcf" else {"plant": plant, "backend": backend, "max_iter": 2}
            json.dump(base, open(cfg, "w"))
            a, b = os.path.join(work, f"a-{plant}-{backend}"), os.path.join(work, f"b-{plant}-{backend}")
            # max_iter 2 ends before convergence: exit 3 (ran, did not converge), outputs written.
            r = run("learn", "--config", cfg, "--quiet", "--out", a, *extra)
            check(r.returncode in (0, 3), f"learn {plant}/{backend}: {r.stderr.strip()}")
            if r.returncode not in (0, 3):
                continue
            first = open(os.path.join(a, "config.json")).read()
            keys = set(json.loads(first))
            check(keys == known, f"config.json of {plant}/{backend}: missing {sorted(known - keys)}, extra {sorted(keys - known)}")
            r = run("learn", "--config", os.path.join(a, "config.json"), "--quiet", "--out", b)
            check(r.returncode in (0, 3), f"learn --config config.json ({plant}/{backend}): {r.stderr.strip()}")
            if r.returncode in (0, 3):
                second = open(os.path.join(b, "config.json")).read()
                check(first == second, f"config.json of {plant}/{backend} is not a fixed point")
                for f in ("problem.json", "iterations.csv"):
                    pa, pb = open(os.path.join(a, f)).read(), open(os.path.join(b, f)).read()
                    if f == "iterations.csv":  # the seconds column is a timing
                        col = pa.splitlines()[0].split(",").index("seconds")
                        strip = lambda t: [",".join(c for i, c in enumerate(l.split(",")) if i != col) for l in t.splitlines()]
                        pa, pb = strip(pa), strip(pb)
                    check(pa == pb, f"{f} of {plant}/{backend} differs when learned from its config.json")
        print(f"README test: {len(subs)} subcommands, {len(known)} config keys, {len(cases)} plant/backend "
              f"fixed points; {len(failures)} failure(s)")
        return 1 if failures else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
