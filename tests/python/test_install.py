# The module from a `cmake --install` into a temporary prefix, imported by the system Python in a
# fresh process from an unrelated directory (no PYTHONPATH into the build tree).
import os
import subprocess
import sys

from conftest import env_path


def test_import_from_an_install_prefix(tmp_path):
    build = env_path("EPINET_BUILD_DIR")
    rel = os.environ.get("EPINET_PYTHON_INSTALL_DIR", "")
    assert rel, "EPINET_PYTHON_INSTALL_DIR is not set"
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", str(build), "--prefix", str(prefix)], check=True, capture_output=True)
    site = prefix / rel
    assert sorted(p.name for p in site.iterdir() if p.name.startswith("epinet"))[-1] == "epinet.pyi"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "EPINET_DATA_DIR")}
    env["PYTHONPATH"] = str(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = """
import sys, epinet
assert epinet.__file__.startswith(sys.argv[1]), epinet.__file__
r = epinet.learn(plant="pointmass", backend="mujoco", seed=1)
model = r.problem["backend_info"]["model"]
assert model.startswith(sys.argv[2] + "/share/epinet/models/"), model
print(epinet.__version__, r.status)
"""
    p = subprocess.run([sys.executable, "-c", code, str(site), str(prefix)], cwd=elsewhere, env=env,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[1] == "converged"
