# epinet.Env / make_env: the learner's plant behind the Gymnasium API. Oracles: the task episode
# the C++ learner ran (its trajectory and cost), the augmented map of problem.json, the network
# mode's own step (for the actuator mode), and copies that must continue bit for bit.
import copy
import pickle

import numpy as np
import pytest

import epinet

CASES = [("cartpole", "linear", 7, {"n": 10}), ("pointmass", "linear", 3, {"n": 6, "T": 200}),
         ("cartpole", "mujoco", 1, {"theta0_max": 2}), ("pointmass", "mujoco", 2, {})]


@pytest.mark.parametrize("plant,backend,seed,config", CASES)
def test_closed_loop_is_the_learners_task_episode(plant, backend, seed, config):
    """u = W obs from the task start: the rewards sum to minus the task's cost, the observations
    are its trajectory, and the episode is truncated (not terminated) after T steps."""
    r = epinet.learn(plant=plant, backend=backend, config=config, seed=seed)
    traj = r.task["trajectory"]
    with epinet.make_env(plant=plant, backend=backend, config=config, seed=seed) as env:
        assert env.max_episode_steps == r.config["T"] == traj.shape[0] - 1
        obs, info = env.reset(options={"state": traj[0]})
        assert info == {"t": 0, "time": 0.0}
        np.testing.assert_array_equal(obs, traj[0])
        total, worst = 0.0, 0.0
        for t in range(1, traj.shape[0]):
            obs, reward, terminated, truncated, info = env.step(r.W @ obs)
            total += reward
            worst = max(worst, np.max(np.abs(obs - traj[t])) / (1 + np.max(np.abs(traj[t]))))
            assert not terminated
            assert truncated == (t == traj.shape[0] - 1)
        assert worst < 1e-11  # only W obs is computed in NumPy
        assert info["t"] == env.t == r.config["T"]
        assert env.time == pytest.approx(r.config["T"] * r.config["dt"])
        assert -total == pytest.approx(r.task["cost"], rel=1e-10)


def test_reward_is_minus_the_learners_cost():
    env = epinet.make_env(plant="cartpole", seed=7)
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=4)
    for _ in range(5):
        u = rng.normal(size=env.action_space.shape)
        _, reward, _, _, info = env.step(u)
        expected = obs @ env.Q @ obs + u @ env.R @ u
        assert reward == pytest.approx(-expected, rel=1e-14)
        assert info["cost"] == -reward
        obs = env.plant.state


def test_linear_env_steps_the_augmented_map():
    env = epinet.make_env(plant="cartpole", backend="linear", n=10, seed=7)
    A, B = env.problem["A"], env.problem["B"]
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=1)
    for _ in range(10):
        u = rng.normal(size=10)
        expected = A @ obs + B @ u
        obs, *_ = env.step(u)
        np.testing.assert_allclose(obs, expected, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("backend", ["linear", "mujoco"])
def test_actuator_mode_is_the_network_mode_with_F_equal_b_x(backend):
    """Driving the actuators with F = b x is the network mode's step from [s; x] with u = 0."""
    net = epinet.make_env(plant="cartpole", backend=backend, n=6, seed=5)
    act = epinet.make_env(plant="cartpole", backend=backend, n=6, seed=5, action="actuator")
    assert act.action_mode == "actuator" and act.observation_space.shape == (4,)
    assert act.action_space.shape == (1,) and act.state_names == net.state_names[:4]
    b = net.problem["b"]
    s0 = np.array([0.05, 0.02, -0.1, 0.3])
    x = np.linspace(-0.4, 0.5, 6)
    obs_n, _ = net.reset(options={"state": np.concatenate([s0, x])})
    obs_a, _ = act.reset(options={"state": s0})
    np.testing.assert_array_equal(obs_a, s0)
    for _ in range(3):
        obs_n, *_ = net.step(np.zeros(6))  # u = 0: x stays, F = b x drives the plant
        obs_a, reward, *_ = act.step(b @ x)
        np.testing.assert_allclose(obs_a, obs_n[:4], rtol=1e-12, atol=1e-14)
        np.testing.assert_array_equal(obs_n[4:], x)


def test_actuator_mode_reward_and_bounds(source_dir):
    model = source_dir / "tests" / "data" / "mjcf" / "tendon_pointmass.xml"
    env = epinet.make_env(model=model, action="actuator", seed=1)
    np.testing.assert_array_equal(env.action_space.low, [-1.0, -1.0])  # the model's ctrlrange
    np.testing.assert_array_equal(env.action_space.high, [1.0, 1.0])
    assert env.actuator_names == ["t1", "t2"]
    obs, _ = env.reset(options={"state": [0.01, -0.02, 0.0, 0.1]})
    Q = env.Q[:4, :4]
    _, reward, *_ = env.step([0.5, -0.5])
    assert reward == pytest.approx(-(obs @ Q @ obs), rel=1e-14)  # no input term in this mode


def test_termination_by_the_fall_rule_and_truncation():
    env = epinet.make_env(plant="cartpole", backend="mujoco", seed=1)
    env.reset(options={"theta0": 30})
    for t in range(1, 1000):
        _, _, terminated, truncated, info = env.step(np.zeros(10))
        assert not truncated
        if terminated:
            break
    assert terminated and info["cut"] == "fell"
    with pytest.raises(RuntimeError, match="episode has ended"):
        env.step(np.zeros(10))
    short = epinet.make_env(plant="cartpole", seed=1, max_episode_steps=3)
    short.reset()
    flags = [short.step(np.zeros(10))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_divergence_terminates():
    env = epinet.make_env(plant="cartpole", backend="linear", seed=1)
    env.reset(options={"theta0": 10})
    for _ in range(2000):
        obs, _, terminated, _, info = env.step(np.full(10, 1e6))
        if terminated:
            break
    assert terminated and info["cut"] == "diverged"


@pytest.mark.parametrize("bad", [np.full(10, np.nan), np.full(10, np.inf), [1.0] * 9, np.zeros((10, 1))])
def test_bad_actions_raise(bad):
    env = epinet.make_env(plant="cartpole", seed=1)
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step(bad)


def test_step_before_reset_raises():
    env = epinet.make_env(plant="pointmass", seed=1)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(10))


def test_reset_draws_from_D_with_the_given_seed():
    env = epinet.make_env(plant="cartpole", seed=1)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert a[1] != c[1]
    half = env.problem["Omega0_half_width"]
    assert abs(a[1]) <= half[1] and half[1] == pytest.approx(np.deg2rad(10))
    np.testing.assert_array_equal(np.delete(a, 1), np.zeros(13))  # only theta is drawn
    with pytest.raises(TypeError, match="unknown option 'bogus'"):
        env.reset(options={"bogus": 1})
    with pytest.raises(epinet.ConfigError, match="divergence bound"):
        env.reset(options={"state": np.full(14, 1e300)})


def test_spaces_names_and_repr():
    env = epinet.make_env(plant="cartpole", backend="linear", n=4, seed=1)
    assert env.observation_space.shape == (8,) and env.action_space.shape == (4,)
    assert env.observation_space.dtype == np.float64
    assert np.all(np.isinf(env.observation_space.low))
    assert env.state_names == ["p", "theta", "v", "omega", "x0", "x1", "x2", "x3"]
    assert env.actuator_names == ["F"]
    assert env.dt == 0.1 and env.unwrapped is env
    sample = env.action_space.sample(0)
    assert sample.shape == (4,) and env.action_space.contains(sample)
    assert "cartpole/linear" in repr(env)
    mj = epinet.make_env(plant="cartpole", backend="mujoco", seed=1)
    assert mj.state_names[:4] == ["slider", "hinge", "slider_vel", "hinge_vel"]


@pytest.mark.parametrize("backend", ["linear", "mujoco"])
def test_deepcopy_and_pickle_continue_bit_for_bit(backend):
    env = epinet.make_env(plant="cartpole", backend=backend, seed=2)
    W0 = env.problem["W0"]  # the stabilising initial policy: the pole stays up
    obs, _ = env.reset(seed=5, options={"theta0": 2})
    rng = np.random.default_rng(3)
    for _ in range(7):
        obs, *_ = env.step(W0 @ obs + rng.normal(size=10) * 0.01)
    copies = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    expected, actions = [], []
    for _ in range(5):
        actions.append(W0 @ obs + rng.normal(size=10) * 0.01)
        expected.append(env.step(actions[-1]))
        obs = expected[-1][0]
    for c in copies:
        assert c.t == 7
        for a, e in zip(actions, expected):
            got = c.step(a)
            np.testing.assert_array_equal(got[0], e[0])
            assert got[1:] == e[1:]
    # the generators are copied too: the next draws agree
    assert np.array_equal(copies[0].reset()[0], env.reset()[0])


def test_render_with_and_without_overlays():
    if not hasattr(epinet, "render_frames"):
        pytest.skip("built without EPINET_RENDER")
    env = epinet.make_env(plant="cartpole", backend="mujoco", seed=1, width=96, height=64)
    bare = epinet.make_env(plant="cartpole", backend="mujoco", seed=1, width=96, height=64, overlays=False)
    for e in (env, bare):
        e.reset(options={"theta0": 5})
    a, b = env.render(), bare.render()
    assert a.shape == (64, 96, 3) and a.dtype == np.uint8 and a.std() > 5
    assert np.abs(a.astype(int) - b).sum() > 0  # the overlays draw something
    env.step(np.ones(10))
    env.step(np.ones(10))
    assert np.abs(env.render().astype(int) - a).sum() > 0  # the scene follows the state
    env.close()
    assert epinet.make_env(plant="cartpole", backend="mujoco", render_mode=None).render() is None
    with pytest.raises(epinet.ConfigError, match="MuJoCo backend"):
        lin = epinet.make_env(plant="cartpole", backend="linear")
        lin.reset()
        lin.render()


def test_generic_mjcf_model(source_dir):
    model = source_dir / "tests" / "data" / "mjcf" / "off_axis_pole.xml"
    r = epinet.learn(model=model, seed=3)
    env = epinet.make_env(model=model, seed=3)
    assert env.observation_space.shape == r.W.shape[1:]
    obs, _ = env.reset(options={"state": r.task["trajectory"][0]})
    for t in range(1, 20):
        obs, _, terminated, _, _ = env.step(r.W @ obs)
        np.testing.assert_allclose(obs, r.task["trajectory"][t], rtol=1e-9, atol=1e-12)
    assert not terminated
