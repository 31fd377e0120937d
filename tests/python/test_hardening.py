# Bad input through every Python entry point: NaN/inf refused naming the caller's keyword,
# os.PathLike wherever a path is, limits on nested dict configs, save() with the command line's
# output-set rules, one-line TypeErrors for wrong keywords, shipped models by name, and a stub
# that matches the module.
import ast
import math
import os
import pathlib

import numpy as np
import pytest

import epinet

HAS_RENDER = hasattr(epinet, "render_frames")

NONFINITE = [
    (lambda v: epinet.learn(plant="pointmass", gamma=v), "gamma"),
    (lambda v: epinet.learn(plant="pointmass", config={"sigma2": v}), "sigma2"),
    (lambda v: epinet.learn(plant="pointmass", config={"lesion": {"units": [1]}, "W0": [[v] * 14] * 10}), "W0"),
    (lambda v: epinet.make_plant(plant="cartpole", dt=v), "dt"),
    (lambda v: epinet.make_env(plant="cartpole", tol=v), "tol"),
    (lambda v: epinet.linearize(dt=v), "dt"),
    (lambda v: epinet.linearize(eps=v), "eps"),
]
if HAS_RENDER:
    NONFINITE += [(lambda v: epinet.render_frames(plant="cartpole", seconds=v), "seconds"),
                  (lambda v: epinet.render_frames(plant="cartpole", duration=v), "duration"),
                  (lambda v: epinet.render_frames(plant="cartpole", theta0_deg=v), "theta0_deg"),
                  (lambda v: epinet.render_frames(plant="cartpole", fps=v), "fps")]


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("call,keyword", NONFINITE, ids=[k for _, k in NONFINITE])
def test_nonfinite_numbers_are_refused_naming_the_keyword(call, keyword, value):
    with pytest.raises(epinet.ConfigError, match=keyword) as e:
        call(value)
    assert "\n" not in str(e.value)
    assert "--" not in str(e.value)  # the caller's keyword, not a command-line flag


@pytest.mark.parametrize("value", [math.nan, math.inf, 1e300])
def test_plant_and_env_refuse_nonfinite_or_huge_inputs(value):
    p = epinet.make_plant(plant="cartpole", seed=7)
    with pytest.raises(ValueError, match="omega0"):
        p.reset(np.full(14, value))
    p.reset(np.zeros(14))
    if math.isfinite(value):  # finite but huge: the state stops being finite, and says so
        with pytest.raises(ValueError, match="no longer finite|diverged"):
            for _ in range(50):
                p.step(np.full(10, value))
        with pytest.raises(RuntimeError, match="reset"):
            p.step(np.zeros(10))
    else:
        with pytest.raises(ValueError, match="u must be finite"):
            p.step(np.full(10, value))
    env = epinet.make_env(plant="cartpole", seed=7)
    env.reset()
    if not math.isfinite(value):
        with pytest.raises(ValueError, match="action must be finite"):
            env.step(np.full(10, value))


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        epinet.make_plant(plant="cartpole").step(np.zeros(10))


def test_out_of_range_arguments():
    with pytest.raises(epinet.ConfigError, match="eps"):
        epinet.linearize(eps=2)
    with pytest.raises(epinet.ConfigError, match="max_episode_steps"):
        epinet.make_env(plant="cartpole", max_episode_steps=0)
    with pytest.raises(epinet.ConfigError, match="action"):
        epinet.make_env(plant="cartpole", action="torque")
    if HAS_RENDER:
        with pytest.raises(epinet.ConfigError, match="width"):
            epinet.render_frames(plant="cartpole", width=0)
        with pytest.raises(epinet.ConfigError, match="duration"):
            epinet.render_frames(plant="cartpole", duration=-1)


def test_pathlike_everywhere(source_dir, tmp_path):
    model = source_dir / "models" / "cartpole.xml"
    assert isinstance(model, pathlib.Path)
    a = epinet.learn(plant="cartpole", backend="mujoco", model=model, theta0_max=2, seed=1)
    b = epinet.learn(plant="cartpole", backend="mujoco", model=str(model), theta0_max=2, seed=1)
    np.testing.assert_array_equal(a.W, b.W)
    cfg = tmp_path / "c.json"
    cfg.write_text('{"plant": "pointmass", "n": 4, "T": 100}')
    assert epinet.learn(config=cfg).config["n"] == 4
    assert epinet.linearize(model=model)["structure"] == "cartpole"
    a.save(tmp_path / "out")
    assert epinet.load(tmp_path / "out").status == a.status
    assert epinet.make_env(model=model, plant="cartpole", backend="mujoco").observation_space.shape == (14,)
    if HAS_RENDER:
        assert epinet.render_frames(policy=tmp_path / "out", model=model, width=32, height=24, duration=0.1).shape[0] == 4


def test_models_by_name_and_relative_to_the_working_directory(source_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # far from the repository
    assert epinet.linearize(model="cartpole")["structure"] == "cartpole"
    assert epinet.linearize(model="cartpole.xml")["structure"] == "cartpole"
    (tmp_path / "mine.xml").write_text((source_dir / "models" / "cartpole.xml").read_text())
    lin = epinet.linearize(model="mine.xml")
    assert lin["structure"] == "cartpole"
    r = epinet.learn(plant="pointmass", backend="mujoco", model="pointmass", seed=2)
    assert r.problem["backend_info"]["model"].endswith("models/pointmass.xml")
    with pytest.raises(epinet.ConfigError):
        epinet.learn(model="no_such_model", seed=1)


def deep(depth):
    d = {}
    for _ in range(depth):
        d = {"a": d}
    return d


@pytest.mark.parametrize("config", [deep(100000), {"lesion": [[[[[[[]]]]]]] * 1}], ids=["deep", "shallow"])
def test_deep_configs_are_refused_not_fatal(config):
    with pytest.raises((epinet.ConfigError, TypeError)):
        epinet.learn(plant="pointmass", config=config)


def test_self_referencing_and_huge_configs():
    d = {"plant": "pointmass"}
    d["self"] = d
    with pytest.raises(epinet.ConfigError, match="nested deeper"):
        epinet.learn(config=d)
    with pytest.raises(epinet.ConfigError, match="more than 1000000 values"):
        epinet.learn(config={"W0": [0.0] * 1000001})
    loop = []
    loop.append(loop)
    with pytest.raises(epinet.ConfigError, match="nested deeper"):
        epinet.learn(plant="pointmass", W0=loop)


def test_save_follows_the_command_lines_rules(tmp_path):
    r = epinet.learn(plant="pointmass", n=4, T=100, seed=1)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("mine")
    with pytest.raises(epinet.ConfigError, match="save"):
        r.save(foreign)
    assert sorted(p.name for p in foreign.iterdir()) == ["thesis.tex"]
    r.save(tmp_path / "set")
    r2 = epinet.learn(plant="pointmass", n=5, T=200, seed=1)
    r2.save(tmp_path / "set")  # an earlier result is replaced whole
    assert epinet.load(tmp_path / "set").config["n"] == 5
    (tmp_path / "file").write_text("x")
    with pytest.raises(epinet.ConfigError):
        r.save(tmp_path / "file")
    with pytest.raises(TypeError, match="path"):
        r.save(3)


WRONG_KEYWORDS = [
    (lambda: epinet.linearize(modle="cartpole"), "modle", "model"),
    (lambda: epinet.make_env(plant="cartpole", acton="network"), None, None),  # a config key: ConfigError
    (lambda: epinet.load(dri="x"), "dri", "dir"),
]
if HAS_RENDER:
    WRONG_KEYWORDS.append((lambda: epinet.render_frames(secs=1), "secs", "seconds"))


@pytest.mark.parametrize("call,keyword,suggestion", WRONG_KEYWORDS)
def test_wrong_keyword_is_one_line_naming_it(call, keyword, suggestion):
    if keyword is None:
        with pytest.raises(epinet.ConfigError, match='unknown config key "acton"'):
            call()
        return
    with pytest.raises(TypeError) as e:
        call()
    text = str(e.value)
    assert "\n" not in text and f"'{keyword}'" in text and f"did you mean '{suggestion}'" in text
    assert "accepted:" in text and "Invoked with" not in text


def test_both_a_name_and_its_alias_is_an_error():
    if not HAS_RENDER:
        pytest.skip("built without EPINET_RENDER")
    with pytest.raises(TypeError, match="multiple values for argument 'duration'"):
        epinet.render_frames(seconds=1, duration=1)


def test_wrong_types_name_the_keyword():
    with pytest.raises(TypeError, match="linearize\\(\\): dt must be a number"):
        epinet.linearize(dt="0.1")
    with pytest.raises(TypeError, match="model must be a path"):
        epinet.linearize(model=3)
    with pytest.raises(TypeError, match="seed must be an integer"):
        epinet.make_env(plant="cartpole").reset(seed=1.5)


def test_stub_matches_the_module(source_dir):
    stub = ast.parse((source_dir / "src" / "epinet" / "python" / "epinet.pyi").read_text())
    declared = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(epinet) if not n.startswith("_")} - {"git_commit"}
    if not HAS_RENDER:
        declared.discard("render_frames")
    assert public == declared
    for cls in ("LearnResult", "Plant", "Env", "Box"):
        node = next(n for n in stub.body if isinstance(n, ast.ClassDef) and n.name == cls)
        members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        attrs = {n for n in dir(getattr(epinet, cls)) if not n.startswith("_")}
        assert attrs <= members, (cls, attrs - members)


def test_signatures_show_1d_arrays_as_1d():
    docs = [epinet.Plant.step.__doc__, epinet.Plant.reset.__doc__, epinet.Plant.task_initial_state.__doc__,
            epinet.Env.step.__doc__, epinet.Env.reset.__doc__]
    for d in docs:
        assert "[m, 1]" not in d and "object" not in d.split("\n")[0].split("->")[-1], d
