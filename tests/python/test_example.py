# examples/learn_cartpole.py runs and writes its figure and frames.
import os
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np

from conftest import load_json


def test_learn_cartpole_example(source_dir, tmp_path):
    out = tmp_path / "example"
    p = subprocess.run([sys.executable, str(source_dir / "examples" / "learn_cartpole.py"), "--out", str(out),
                        "--frames", "3"], capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stderr
    assert "converged" in p.stdout
    fig = mpimg.imread(out / "convergence.png")
    assert fig.shape[0] > 100 and fig.shape[1] > 100 and fig[..., :3].std() > 0.01
    frames = sorted(out.glob("frame_*.png"))
    assert len(frames) == 3
    imgs = [mpimg.imread(f)[..., :3] for f in frames]
    assert all(img.shape == (240, 320, 3) for img in imgs)
    assert np.abs(imgs[0] - imgs[-1]).mean() > 0  # the pole moves
    assert load_json(out / "run" / "result.json")["status"] == "converged"
