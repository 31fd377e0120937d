# Results that persist: LearnResult and Plant through pickle (also across processes) and
# copy.deepcopy, epinet.load of any `epinet learn` output (its files written back byte for byte),
# and the __repr__ that says what a result is.
import copy
import pickle
import subprocess
import sys

import numpy as np
import pytest

import epinet
from conftest import cli_learn, load_json, matrix

RUNS = [  # (plant, backend, seed, config): converged, MuJoCo, lesioned, diverged, generic MJCF
    ("cartpole", "linear", 7, {"n": 10}),
    ("cartpole", "mujoco", 1, {"theta0_max": 2}),
    ("pointmass", "linear", 3, {"n": 6, "T": 200, "lesion": {"units": [1, 2], "at": 3}}),
    ("cartpole", "linear", 1, {"W0": "zero"}),
]


def same_result(a, b):
    assert a.status == b.status and a.message == b.message and a.iterations_run == b.iterations_run
    for key in ("W", "W_star", "W_star_paper"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert a.W_rel_err == b.W_rel_err and a.J_ratio == b.J_ratio and a.task_success == b.task_success
    np.testing.assert_array_equal(a.task["trajectory"], b.task["trajectory"])
    assert a.task["cost"] == b.task["cost"]
    assert a.config == b.config
    for col, values in a.iterations.items():
        np.testing.assert_array_equal(values, b.iterations[col], err_msg=col)
    for key in ("A", "B", "Q", "R", "b", "W0"):
        np.testing.assert_array_equal(a.problem[key], b.problem[key], err_msg=key)


@pytest.mark.parametrize("plant,backend,seed,config", RUNS)
def test_pickle_and_deepcopy_keep_everything(tmp_path, plant, backend, seed, config):
    r = epinet.learn(plant=plant, backend=backend, config=config, seed=seed)
    for c in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r)):
        same_result(c, r)
    # an unpickled result saves the files of the original
    r.save(tmp_path / "a")
    pickle.loads(pickle.dumps(r)).save(tmp_path / "b")
    for name in ("config.json", "problem.json", "iterations.csv", "result.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_pickle_across_processes(tmp_path):
    r = epinet.learn(plant="cartpole", backend="mujoco", config={"theta0_max": 2}, seed=1)
    (tmp_path / "r.pkl").write_bytes(pickle.dumps(r))
    code = ("import pickle, sys, numpy as np; r = pickle.load(open(sys.argv[1], 'rb')); "
            "np.save(sys.argv[2], r.W); print(r.status, repr(r.W_rel_err)); "
            "open(sys.argv[3], 'wb').write(pickle.dumps(r))")
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path / "r.pkl"), str(tmp_path / "W.npy"),
                        str(tmp_path / "back.pkl")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == [r.status, repr(r.W_rel_err)]
    np.testing.assert_array_equal(np.load(tmp_path / "W.npy"), r.W)
    same_result(pickle.loads((tmp_path / "back.pkl").read_bytes()), r)


@pytest.mark.parametrize("plant,backend,seed,config", RUNS)
def test_load_a_cli_output(cli, tmp_path, plant, backend, seed, config):
    out = cli_learn(cli, tmp_path, "cli", plant, backend, seed, config)
    res = load_json(out / "result.json")
    r = epinet.load(out)
    assert r.status == res["status"] and r.iterations_run == res["iterations"]
    np.testing.assert_array_equal(r.W, np.asarray(matrix(res["W"])))
    assert r.task_success == res["task_success"]
    assert r.task["cost"] == res["task"]["cost"]  # the task episode is rebuilt from W
    np.testing.assert_array_equal(r.iterations["k"], np.arange(res["iterations"])[:len(r.iterations["k"])])
    # the same result as learning it here (timing aside)
    fresh = epinet.learn(plant=plant, backend=backend, config=config, seed=seed)
    np.testing.assert_array_equal(r.W, fresh.W)
    np.testing.assert_array_equal(r.task["trajectory"], fresh.task["trajectory"])
    np.testing.assert_array_equal(r.iterations["W_rel_err"], fresh.iterations["W_rel_err"])
    # save() writes the set back byte for byte; load(result.json) is the same as load(dir)
    r.save(tmp_path / "again")
    for f in out.iterdir():
        assert (tmp_path / "again" / f.name).read_bytes() == f.read_bytes(), f.name
    same_result(epinet.load(out / "result.json"), r)


def test_load_refuses_what_is_not_a_learn_output(tmp_path):
    with pytest.raises(epinet.ConfigError, match="not a directory"):
        epinet.load(tmp_path / "missing")
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "notes.txt").write_text("hi")
    with pytest.raises(epinet.ConfigError, match="no config.json"):
        epinet.load(tmp_path / "x")
    r = epinet.learn(plant="pointmass", n=4, T=100, seed=1)
    r.save(tmp_path / "r")
    (tmp_path / "r" / "result.json").write_text("{")
    with pytest.raises(epinet.ConfigError, match="not valid JSON"):
        epinet.load(tmp_path / "r")
    with pytest.raises(ValueError):
        pickle.loads(pickle.dumps(r).replace(b"result.json", b"resulx.json"))
    # a config.json that does not give the recorded b (here: another seed) is refused
    r.save(tmp_path / "s")
    cfg = tmp_path / "s" / "config.json"
    cfg.write_text(cfg.read_text().replace('"seed": 1', '"seed": 2'))
    with pytest.raises(epinet.ConfigError, match="readout b"):
        epinet.load(tmp_path / "s")


def test_plant_pickle_keeps_its_state():
    p = epinet.make_plant(plant="cartpole", backend="mujoco", config={"n": 6}, seed=5)
    p.set_lesion([1])
    p.reset(p.task_initial_state(8.0))
    for _ in range(4):
        p.step(np.full(6, 0.3))
    for c in (pickle.loads(pickle.dumps(p)), copy.deepcopy(p)):
        np.testing.assert_array_equal(c.state, p.state)
        assert c.lesion == [1]
    c = copy.deepcopy(p)
    for _ in range(5):
        np.testing.assert_array_equal(c.step(np.full(6, -0.2)), p.step(np.full(6, -0.2)))


def test_repr_says_status_plant_n_and_error():
    r = epinet.learn(plant="cartpole", backend="linear", n=10, seed=7)
    text = repr(r)
    assert text.startswith("<epinet.LearnResult cartpole/linear n=10 seed=7: converged after ")
    assert f"W_rel_err {r.W_rel_err:.3e}" in text and text.endswith("task ok>")
    failed = epinet.learn(plant="cartpole", W0="zero", seed=1)
    assert failed.status == "diverged" and not failed.task_success and not failed.converged
    assert "diverged" in repr(failed) and "task FAILED" in repr(failed)
    assert repr(epinet.make_plant(plant="pointmass", n=4)).startswith("<epinet.Plant pointmass/linear n=4")


def test_load_a_generic_mjcf_output(cli, source_dir, tmp_path):
    from conftest import run_cli
    model = source_dir / "tests" / "data" / "mjcf" / "off_axis_pole.xml"
    out = tmp_path / "cli"
    rc, _, err = run_cli(cli, "learn", "--model", model, "--seed", 3, "--out", out, "--quiet")
    assert rc == 0, err
    r = epinet.load(out)
    res = load_json(out / "result.json")
    assert r.problem["plant"] == "mjcf" and r.status == res["status"]
    np.testing.assert_array_equal(r.W, matrix(res["W"]))
    np.testing.assert_array_equal(r.to_dict()["operating_point"]["qpos"], res["operating_point"]["qpos"])
    assert r.task_success == res["task_success"]
    r.save(tmp_path / "again")
    for f in out.iterdir():
        assert (tmp_path / "again" / f.name).read_bytes() == f.read_bytes(), f.name
    same_result(pickle.loads(pickle.dumps(r)), r)
