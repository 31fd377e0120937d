# epinet.render_frames: headless frames as one (N, H, W, 3) uint8 array, the frames that
# `epinet render --frames` writes for the same policy.
import numpy as np
import pytest

import epinet
from conftest import run_cli

pytestmark = pytest.mark.skipif(not hasattr(epinet, "render_frames"), reason="built without EPINET_RENDER")


@pytest.fixture(scope="module")
def cartpole():
    return epinet.learn(plant="cartpole", backend="linear", config={"n": 10}, seed=7)


def test_shape_dtype_and_motion(cartpole):
    frames = epinet.render_frames(plant="cartpole", policy=cartpole, width=160, height=120, seconds=2.0)
    assert frames.dtype == np.uint8
    assert frames.shape == (61, 120, 160, 3)  # t = 0 and 30 frames per simulated second
    assert frames.flags.c_contiguous
    diffs = np.abs(np.diff(frames.astype(np.int16), axis=0)).mean(axis=(1, 2, 3))
    assert np.all(diffs > 0), "two consecutive frames are identical"
    assert frames.std() > 10  # not a blank image


def test_frames_are_the_command_lines(cli, tmp_path, cartpole):
    cartpole.save(tmp_path / "result")
    rc, _, err = run_cli(cli, "render", "--plant", "cartpole", "--policy", tmp_path / "result" / "result.json",
                         "--frames", tmp_path / "frames", "--width", 96, "--height", 64, "--duration", 1, "--quiet")
    assert rc == 0, err
    pngs = sorted((tmp_path / "frames").glob("frame_*.png"))
    import matplotlib.image as mpimg
    expected = np.stack([(mpimg.imread(p)[..., :3] * 255).round().astype(np.uint8) for p in pngs])
    from_result = epinet.render_frames(policy=cartpole, width=96, height=64, seconds=1.0)
    from_file = epinet.render_frames(plant="cartpole", policy=tmp_path / "result", width=96, height=64, seconds=1.0)
    np.testing.assert_array_equal(from_result, expected)
    np.testing.assert_array_equal(from_file, expected)


def test_pointmass_and_errors():
    r = epinet.learn(plant="pointmass", backend="linear", config={"n": 4, "T": 100}, seed=1)
    frames = epinet.render_frames(policy=r, width=64, height=48, seconds=0.5, fps=10)
    assert frames.shape == (6, 48, 64, 3)
    with pytest.raises(epinet.ConfigError, match="camera"):
        epinet.render_frames(policy=r, camera="nope", seconds=0.5)
    with pytest.raises(epinet.ConfigError):
        epinet.render_frames(policy=r, width=0, seconds=0.5)
    with pytest.raises(epinet.ConfigError, match="lesion unit 9"):
        epinet.render_frames(policy=r, lesion=[9], seconds=0.5)
