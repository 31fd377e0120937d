# Shared fixtures of the Python module's tests. ctest (tests/CMakeLists.txt) sets
#   PYTHONPATH          <build>/python, where the module is built
#   EPINET_BINARY       the `epinet` command line of the same build
#   EPINET_BUILD_DIR    the build tree (for `cmake --install`)
#   EPINET_SOURCE_DIR   the source tree
#   EPINET_PYTHON_INSTALL_DIR   the module's install directory relative to the prefix
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import epinet


def env_path(name):
    value = os.environ.get(name)
    if not value:
        pytest.skip(f"{name} is not set (run these tests through ctest)")
    return Path(value)


@pytest.fixture(scope="session")
def cli():
    return env_path("EPINET_BINARY")


@pytest.fixture(scope="session")
def source_dir():
    return env_path("EPINET_SOURCE_DIR")


def run_cli(cli, *args, cwd=None):
    """Runs `epinet ARGS`; returns (exit status, stdout, stderr)."""
    p = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def cli_learn(cli, tmp_path, name, plant, backend, seed, config):
    """`epinet learn` with CONFIG as a --config file; returns the output directory."""
    cfg = tmp_path / f"{name}.json"
    cfg.write_text(json.dumps(config))
    out = tmp_path / name
    rc, _, err = run_cli(cli, "learn", "--plant", plant, "--backend", backend, "--seed", seed,
                         "--config", cfg, "--out", out, "--quiet")
    assert rc in (0, 3) and (out / "result.json").exists(), err  # 3: ran, did not converge (outputs written)
    return out


def load_json(path):
    return json.loads(Path(path).read_text())


def matrix(rows):
    return np.array(rows, dtype=np.float64)
