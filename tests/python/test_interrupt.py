# Interruptible, observable learning: the per-iteration callback (its records are the run's own,
# False stops the run, an exception propagates), Ctrl-C during a long learn, and epinet's
# warnings as Python warnings.
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import epinet


def test_callback_sees_every_iteration_with_the_runs_numbers():
    seen = []
    r = epinet.learn(plant="cartpole", backend="linear", n=10, seed=7, callback=seen.append)
    assert r.status == "converged"
    assert [s["k"] for s in seen] == list(r.iterations["k"])
    # W_rel_err of W_{k+1} against W*: the column of iterations.csv, to the bit
    np.testing.assert_array_equal([s["W_rel_err"] for s in seen], r.iterations["W_rel_err"])
    np.testing.assert_array_equal([s["episode_cost"] for s in seen], r.iterations["episode_cost"])
    np.testing.assert_array_equal(seen[-1]["W"], r.W)  # the last W_{k+1} is the result
    assert seen[0]["W_k"].shape == r.W.shape and np.isnan(seen[0]["dH_rel"])
    # a callback changes nothing else
    plain = epinet.learn(plant="cartpole", backend="linear", n=10, seed=7)
    np.testing.assert_array_equal(plain.W, r.W)


def test_callback_returning_false_stops_the_run():
    r = epinet.learn(plant="pointmass", n=6, T=200, seed=3, callback=lambda info: info["k"] < 2)
    assert r.status == "stopped" and r.iterations_run == 3
    assert "stopped by the caller after 3 episodes" in r.message
    assert list(r.iterations["k"]) == [0, 1, 2]
    # None (no return value) means go on
    assert epinet.learn(plant="pointmass", n=6, T=200, seed=3, callback=lambda info: None).status == "converged"


def test_callback_exception_propagates():
    def boom(info):
        raise ZeroDivisionError("from the callback")
    with pytest.raises(ZeroDivisionError, match="from the callback"):
        epinet.learn(plant="pointmass", n=6, T=200, seed=3, callback=boom)
    with pytest.raises(TypeError, match="callback must be callable"):
        epinet.learn(plant="pointmass", callback=3)


RUNS = {  # a run whose every iteration takes seconds (n = 32, T = 4000: a QR of a 4000 x 2346
          # matrix each, on a worker thread), and one of many short iterations (on the calling thread)
    "long iterations": 'plant="cartpole", n=32, T=4000, max_iter=50, tol=1e-300, seed=1',
    "short iterations": 'plant="pointmass", n=10, T=500, max_iter=1000, tol=1e-300, seed=1',
}


@pytest.mark.parametrize("run", RUNS.values(), ids=RUNS.keys())
def test_keyboard_interrupt_within_a_fraction_of_a_second(run):
    """SIGINT during a learn: KeyboardInterrupt within half a second (not at the end of the run,
    nor of a long iteration); a later learn works, and the interpreter exits cleanly."""
    code = textwrap.dedent("""
        import os, signal, threading, time, epinet
        t = {}
        def interrupt():
            t["sent"] = time.perf_counter()
            os.kill(os.getpid(), signal.SIGINT)
        threading.Timer(1.0, interrupt).start()
        start = time.perf_counter()
        try:
            epinet.learn(RUN)
            print("finished", time.perf_counter() - start)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t["sent"])
        r = epinet.learn(plant="pointmass", n=4, T=100, seed=1)
        print(r.status)
    """).replace("epinet.learn(RUN)", f"epinet.learn({run})")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.split("\n")
    word, seconds = lines[0].split()
    assert word == "interrupted", p.stdout
    assert float(seconds) < 0.5
    assert lines[1] == "converged"


def test_warnings_are_python_warnings(source_dir):
    model = source_dir / "tests" / "data" / "mjcf" / "cart_two_poles.xml"
    with pytest.warns(epinet.EpinetWarning, match="joints not in the state.*hinge_down"):
        epinet.learn(model=model, joints=["slider", "hinge_up"], seed=1, max_iter=2)
    assert issubclass(epinet.EpinetWarning, UserWarning)
