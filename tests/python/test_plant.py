# epinet.make_plant: the learner's Plant (core/plant.h) driven from NumPy. Its steps reproduce the
# task episode the C++ learner ran after learning (LearnResult.task["trajectory"], Ω_0 … Ω_T on the
# learner's own plant object), and on the linear backend they are the augmented map of problem.json.
import numpy as np
import pytest

import epinet

CASES = [("cartpole", "linear", 7, {"n": 10}), ("pointmass", "linear", 3, {"n": 6, "T": 200}),
         ("cartpole", "mujoco", 1, {"theta0_max": 2}), ("pointmass", "mujoco", 2, {})]


@pytest.mark.parametrize("plant,backend,seed,config", CASES)
def test_step_reproduces_the_learners_task_episode(plant, backend, seed, config):
    r = epinet.learn(plant=plant, backend=backend, config=config, seed=seed)
    traj = r.task["trajectory"]
    p = epinet.make_plant(plant=plant, backend=backend, config=config, seed=seed)
    np.testing.assert_array_equal(p.problem["b"], r.problem["b"])  # same b from the same seed
    assert (p.state_dim, p.input_dim) == (r.W.shape[1], r.W.shape[0])
    assert traj.shape == (r.config["T"] + 1, p.state_dim)
    np.testing.assert_array_equal(p.task_initial_state(), traj[0])
    omega = p.reset(traj[0])
    np.testing.assert_array_equal(omega, traj[0])
    worst = 0.0
    for t in range(1, traj.shape[0]):
        omega = p.step(r.W @ omega)  # u = W Ω, noise-free, as the task check
        worst = max(worst, np.max(np.abs(omega - traj[t])) / (1 + np.max(np.abs(traj[t]))))
    # Only W Ω is computed in NumPy (its summation order may differ from Eigen's in the last bit).
    assert worst < 1e-11
    np.testing.assert_array_equal(p.state, omega)


def test_linear_plant_is_the_augmented_map():
    p = epinet.make_plant(plant="cartpole", backend="linear", config={"n": 10}, seed=7)
    A, B = p.problem["A"], p.problem["B"]
    rng = np.random.default_rng(0)
    omega = p.reset(rng.uniform(-0.1, 0.1, p.state_dim))
    for _ in range(20):
        u = rng.normal(size=p.input_dim)
        expected = A @ omega + B @ u
        omega = p.step(u)
        np.testing.assert_allclose(omega, expected, rtol=1e-13, atol=1e-13)  # the open loop grows the state: relative


def test_lesion_disconnects_units():
    p = epinet.make_plant(plant="cartpole", backend="mujoco", config={"n": 6}, seed=5)
    x0 = np.concatenate([np.zeros(4), np.linspace(0.1, 0.6, 6)])  # upright, at rest, network active
    p.reset(x0)
    assert np.abs(p.step(np.zeros(6))[:4]).max() > 1e-4  # the readout b x pushes the cart
    p.set_lesion(list(range(6)))  # every column of b zeroed: nothing reaches the plant
    p.reset(x0)
    omega = p.step(np.zeros(6))
    np.testing.assert_array_equal(omega[:4], np.zeros(4))
    np.testing.assert_array_equal(omega[4:], x0[4:])  # units integrate u = 0
    p.set_lesion([])
    p.reset(x0)
    assert np.abs(p.step(np.zeros(6))[:4]).max() > 1e-4
    with pytest.raises(ValueError):
        p.set_lesion([6])
    with pytest.raises(ValueError):
        p.set_lesion("0,1")


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros((14, 1)), np.zeros((2, 7)), np.zeros(14, dtype=complex),
                                 np.array(["a"] * 14), np.array([None] * 14), np.zeros(14, dtype=bool), 1.0])
def test_wrong_shape_or_dtype_is_a_value_error(bad):
    p = epinet.make_plant(plant="cartpole", seed=7)
    with pytest.raises(ValueError):
        p.reset(bad)
    p.reset(np.zeros(14))
    with pytest.raises(ValueError):
        p.step(bad[:10] if getattr(bad, "ndim", 0) == 1 else bad)


def test_integer_and_list_inputs_are_converted():
    p = epinet.make_plant(plant="cartpole", seed=7)
    a = p.reset([0] * 14)
    b = p.reset(np.zeros(14, dtype=np.float32))
    np.testing.assert_array_equal(a, b)
    p.reset(np.zeros(14))
    a = p.step(list(range(10)))
    p.reset(np.zeros(14))
    b = p.step(np.arange(10.0))
    np.testing.assert_array_equal(a, b)


def test_make_plant_config_errors():
    with pytest.raises(epinet.ConfigError, match="unknown config key"):
        epinet.make_plant(config={"bogus": 1})
    with pytest.raises(epinet.ConfigError):
        epinet.make_plant(plant="cartpole", backend="mujoco", model="/nonexistent.xml")


def test_linearize_matches_the_paper_side():
    lin = epinet.linearize(plant="cartpole", dt=0.1)
    for key in ("A_c", "B_c", "A_d_mujoco", "B_d_mujoco", "A_d_zoh", "B_d_zoh", "A_d_euler", "B_d_euler"):
        assert isinstance(lin[key], np.ndarray) and lin[key].dtype == np.float64, key
    assert lin["A_c"].shape == (4, 4) and lin["B_c"].shape == (4, 1)
    # forward Euler of the continuous linearisation, as docs/method.md §6 defines it
    np.testing.assert_allclose(lin["A_d_euler"], np.eye(4) + 0.1 * lin["A_c"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(lin["B_d_euler"], 0.1 * lin["B_c"], rtol=0, atol=1e-12)
    assert lin["structure"] == "cartpole"
    assert lin["paper"]["max_abs_diff_A_c"] < 1e-4
    with pytest.raises(epinet.ConfigError, match="dt"):
        epinet.linearize(plant="cartpole", dt=-1)
