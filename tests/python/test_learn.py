# epinet.learn against the command line: same W bit for bit, the same output files, the same
# error messages, and W against an independent solution of the discounted DARE (docs/method.md §1).
import csv
import json
import threading

import numpy as np
import pytest

import epinet
from conftest import cli_learn, load_json, matrix, run_cli

CASES = [  # (plant, backend, seed, config)
    ("cartpole", "linear", 7, {"n": 10}),
    ("pointmass", "linear", 3, {"n": 6, "T": 200}),
    ("cartpole", "mujoco", 1, {"theta0_max": 2}),
    ("cartpole", "mujoco", 5, {"n": 6}),  # falls: the run ends early, still bit for bit
    ("pointmass", "mujoco", 2, {}),
]


def test_version_is_the_command_lines(cli):
    rc, out, _ = run_cli(cli, "--version")
    assert rc == 0
    assert out.split()[:2] == ["epinet", epinet.__version__]
    assert epinet.git_commit and out.split()[2].strip("()").startswith(epinet.git_commit.split("-")[0][:7])


@pytest.mark.parametrize("plant,backend,seed,config", CASES)
def test_W_bit_identical_to_cli(cli, tmp_path, plant, backend, seed, config):
    out = cli_learn(cli, tmp_path, "cli", plant, backend, seed, config)
    res = load_json(out / "result.json")
    r = epinet.learn(plant=plant, backend=backend, config=config, seed=seed)
    assert r.status == res["status"]
    assert r.iterations_run == res["iterations"]
    assert r.W.shape == (r.problem["n"], r.problem["n"] + 2 * r.problem["m"])
    np.testing.assert_array_equal(r.W, matrix(res["W"]))  # bit for bit
    np.testing.assert_array_equal(r.W_star, matrix(res["W_star"]))
    assert r.W_rel_err == res["W_rel_err"]
    assert r.task_success == res["task_success"]
    prob = load_json(out / "problem.json")
    for key in ("A", "B", "Q", "R", "b", "W0"):
        np.testing.assert_array_equal(r.problem[key], matrix(prob[key]), err_msg=key)
    # iterations: one array per iterations.csv column, equal values (timing aside)
    with open(out / "iterations.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(r.iterations) == list(rows[0].keys())
    for col, values in r.iterations.items():
        assert len(values) == len(rows)
        if col == "seconds":
            continue
        if col == "solver":
            assert list(values) == [row[col] for row in rows]
            continue
        np.testing.assert_array_equal(values.astype(np.float64), [float(row[col]) for row in rows], err_msg=col)


def test_save_writes_the_files_of_cli(cli, tmp_path):
    plant, backend, seed, config = CASES[0]
    out = cli_learn(cli, tmp_path, "cli", plant, backend, seed, config)
    r = epinet.learn(plant=plant, backend=backend, config=config, seed=seed)
    r.save(tmp_path / "py")
    names = sorted(p.name for p in out.iterdir())
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == names
    assert names == ["config.json", "iterations.csv", "problem.json", "result.json"]
    for name in ("config.json", "problem.json"):
        assert (tmp_path / "py" / name).read_text() == (out / name).read_text(), name
    def drop_time(text):  # every column but the timing one
        rows = [line.split(",") for line in text.splitlines()]
        i = rows[0].index("seconds")
        return [row[:i] + row[i + 1:] for row in rows]
    assert drop_time((tmp_path / "py" / "iterations.csv").read_text()) == drop_time((out / "iterations.csv").read_text())
    a, b = load_json(tmp_path / "py" / "result.json"), load_json(out / "result.json")
    for d in (a, b):
        del d["wall_s"], d["learn_s"]
    assert a == b
    d = r.to_dict()
    np.testing.assert_array_equal(d["W"], r.W)
    assert d["config"]["n"] == 10 and d["status"] == r.status and d["iterations_run"] == r.iterations_run
    # to_dict holds result.json (one writer for both): every key, the same values.
    res = load_json(tmp_path / "py" / "result.json")
    assert d["iterations_run"] == res.pop("iterations")
    for key, value in res.items():
        if key == "task":
            for k, v in value.items():
                assert d["task"][k] == v, k
        elif isinstance(value, list):
            np.testing.assert_array_equal(np.asarray(d[key], dtype=float), np.asarray(value, dtype=float), err_msg=key)
        else:
            assert d[key] == value, key


def discounted_dare(A, B, Q, R, gamma, W0, iters=60):
    """Hewer's iteration from an admissible W0: P_W from the Stein equation (Kronecker solve),
    W ← −γ (R + γ B'PB)⁻¹ B'PA; the result is checked by its DARE residual."""
    n = A.shape[0]
    W = W0
    for _ in range(iters):
        Acl = np.sqrt(gamma) * (A + B @ W)
        assert max(abs(np.linalg.eigvals(Acl))) < 1, "W is not admissible"
        # P = Q + W'RW + Acl' P Acl  →  (I − Acl' ⊗ Acl') vec P = vec(Q + W'RW)
        rhs = (Q + W.T @ R @ W).reshape(-1, order="F")
        P = np.linalg.solve(np.eye(n * n) - np.kron(Acl.T, Acl.T), rhs).reshape(n, n, order="F")
        P = (P + P.T) / 2
        W_next = -gamma * np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A)
        if np.linalg.norm(W_next - W) <= 1e-15 * np.linalg.norm(W_next):
            W = W_next
            break
        W = W_next
    residual = Q + gamma * A.T @ P @ A - gamma**2 * A.T @ P @ B @ np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A) - P
    assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(P)
    return W


@pytest.mark.parametrize("plant,seed,config", [("cartpole", 7, {"n": 10}), ("pointmass", 3, {"n": 6, "T": 200})])
def test_W_is_the_DARE_optimum(plant, seed, config):
    r = epinet.learn(plant=plant, backend="linear", config=config, seed=seed)
    assert r.status == "converged"
    pr = r.problem
    W_dare = discounted_dare(pr["A"], pr["B"], pr["Q"], pr["R"], pr["gamma"], pr["W0"])
    rel = lambda X: np.linalg.norm(X - W_dare) / np.linalg.norm(W_dare)
    assert rel(r.W_star) < 1e-10
    assert rel(r.W) < 1e-8
    assert abs(rel(r.W) - r.W_rel_err) < 1e-9


BAD_CONFIGS = [
    {"nn": 3},
    {"n": 0},
    {"gamma": "high"},
    {"T": 5},  # fewer samples than features: refused by Resolve
    {"W0": [[1.0, 2.0]]},
    {"plant": "bicycle"},
    {"lesion": {"units": [99]}},
    {"model": "cartpole.xml"},  # a MuJoCo key on the linear backend
    {"backend": "mujoco", "model": "/nonexistent/cartpole.xml"},
]


@pytest.mark.parametrize("config", BAD_CONFIGS, ids=lambda c: json.dumps(c))
def test_bad_config_raises_the_cli_message(cli, tmp_path, config):
    cfg = tmp_path / "bad.json"
    cfg.write_text(json.dumps(config))
    out = tmp_path / "out"
    rc, stdout, stderr = run_cli(cli, "learn", "--config", cfg, "--out", out)
    assert rc == 2 and not out.exists()
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("epinet: error: ")
    with pytest.raises(epinet.ConfigError) as e:
        epinet.learn(config=config)
    # The command line names the config file first (a key's message of a file); the rest is the same.
    cli_message = lines[0][len("epinet: error: "):]
    if cli_message.startswith(f"{cfg}: "):
        cli_message = cli_message[len(f"{cfg}: "):]
    assert str(e.value) == cli_message
    assert isinstance(e.value, ValueError)


def test_keyword_arguments_are_config_keys():
    with pytest.raises(epinet.ConfigError, match='config key "seed" must be non-negative'):
        epinet.learn(plant="pointmass", seed=-1)
    with pytest.raises(epinet.ConfigError, match="unknown plant"):
        epinet.learn(plant="bicycle")
    # keyword arguments override the config's keys, as the command line's flags override --config
    a = epinet.learn(plant="pointmass", config={"n": 4, "seed": 9, "T": 100}, seed=2)
    b = epinet.learn(config={"plant": "pointmass", "n": 4, "seed": 2, "T": 100})
    np.testing.assert_array_equal(a.W, b.W)
    # any config key as a keyword argument, over the dict's value
    c = epinet.learn(plant="pointmass", config={"n": 5, "T": 100}, seed=2, n=4)
    np.testing.assert_array_equal(c.W, a.W)
    with pytest.raises(epinet.ConfigError, match='unknown config key "bogus"'):
        epinet.learn(plant="pointmass", bogus=1)


def test_numpy_values_in_config():
    W0 = np.zeros((4, 8))
    a = epinet.learn(plant="pointmass", config={"n": np.int64(4), "T": 100, "W0": W0, "gamma": np.float32(0.99)}, seed=2)
    b = epinet.learn(plant="pointmass", config={"n": 4, "T": 100, "W0": W0.tolist(), "gamma": float(np.float32(0.99))}, seed=2)
    np.testing.assert_array_equal(a.W, b.W)
    with pytest.raises(epinet.ConfigError, match="W0"):  # wrong shape: Resolve's message
        epinet.learn(plant="pointmass", config={"n": 4, "T": 100, "W0": np.zeros((3, 8))})
    with pytest.raises(TypeError):
        epinet.learn(config={"n": {1, 2}})


def test_two_threads_learn_as_one_after_the_other():
    jobs = [dict(plant="cartpole", backend="linear", config={"n": 10}, seed=7),
            dict(plant="pointmass", backend="mujoco", config={}, seed=2),
            dict(plant="cartpole", backend="mujoco", config={"theta0_max": 2}, seed=1)]
    sequential = [epinet.learn(**j) for j in jobs]
    concurrent = [None] * len(jobs)
    errors = []

    def work(i):
        try:
            concurrent[i] = epinet.learn(**jobs[i])
        except Exception as e:  # surfaced below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for s, c in zip(sequential, concurrent):
        assert s.status == c.status and s.iterations_run == c.iterations_run
        np.testing.assert_array_equal(s.W, c.W)
        np.testing.assert_array_equal(s.iterations["episode_cost"], c.iterations["episode_cost"])


def test_help_shows_docstrings():
    assert "Algorithm 1" in epinet.learn.__doc__
    assert "ndarray" in epinet.render_frames.__doc__ if hasattr(epinet, "render_frames") else True
    assert "Omega" in epinet.Plant.step.__doc__


def test_model_alone_is_the_generic_mjcf_plant(cli, source_dir, tmp_path):
    """learn(model=FILE) without plant= is `epinet learn --model FILE`: the generic MJCF plant on
    MuJoCo, bit for bit the command line's W and operating point."""
    model = source_dir / "tests" / "data" / "mjcf" / "off_axis_pole.xml"
    out = tmp_path / "cli"
    rc, _, err = run_cli(cli, "learn", "--model", model, "--seed", 3, "--out", out, "--quiet")
    assert rc == 0, err
    res = load_json(out / "result.json")
    r = epinet.learn(model=str(model), seed=3)
    assert r.problem["plant"] == "mjcf" and r.problem["backend"] == "mujoco"
    assert r.status == res["status"] == "converged"
    assert r.task_success and res["task_success"]
    np.testing.assert_array_equal(r.W, matrix(res["W"]))
    op = r.to_dict()["operating_point"]
    np.testing.assert_array_equal(op["qpos"], res["operating_point"]["qpos"])
    with pytest.raises(epinet.ConfigError, match="need --backend mujoco"):
        epinet.learn(plant="cartpole", backend="linear", model=str(model))
