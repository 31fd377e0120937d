#!/usr/bin/python3
"""roa.png and roa.svg for `epinet roa` from the files it wrote (roa.csv, roa.json).

Usage: /usr/bin/python3 scripts/plot_roa.py DIR
Exit status 3 (with a one-line message) if matplotlib is missing; 1 with a one-line message
naming the file for a missing, empty or malformed roa.csv or roa.json (an unknown plant or
outcome word included); the inputs are untouched and no figure is written.

One panel per controller: MuJoCo's map of the slice (a return shaded by its time, the other
outcomes in flat colours), the boundary of the linearisation's basin, each certified ellipse with
its share of the slice, and the 1-D basin along x at y = 0; the title gives the returned share on
MuJoCo and on the linearisation, and a certificate with a grid point inside it that did not return
is said in red (docs/roa.md).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from report_lib import run_one_line, save_figure, style  # noqa: E402
from roa_lib import draw_roa, from_roa_dir  # noqa: E402


def main(d):
    plt = style()
    if plt is None:
        print("plot_roa.py: matplotlib is not installed for %s (Debian: apt-get install python3-matplotlib); "
              "roa.csv/roa.json were written, roa.png was not" % sys.executable, file=sys.stderr)
        return 3
    # roa.csv and roa.json are read and checked in full before anything is drawn.
    return run_one_line("plot_roa.py", d, lambda: save_figure(plt, draw_roa(plt, from_roa_dir(d)), d, "roa"))

if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: plot_roa.py DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
