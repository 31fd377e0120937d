#!/usr/bin/env bash
# Installs the build into a temporary prefix, builds a consumer project against it with
# find_package(epinet), and runs the installed `epinet` from another directory, so that
# nothing can come from the source or build tree.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" > "$work/install.log"
for f in bin/epinet share/epinet/models/cartpole.xml share/epinet/scripts/report.py \
         include/epinet/epinet.h include/epinet/core/build_info.h lib/cmake/epinet/epinetConfig.cmake; do
  [ -e "$prefix/$f" ] || { echo "install_test: $f was not installed"; exit 1; }
done

# A consumer project, configured and built against the prefix only.
cmake -S "$src/tests/install/consumer" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$prefix" > "$work/consumer.log"
cmake --build "$work/consumer" >> "$work/consumer.log"
out=$(cd "$work" && env -u EPINET_DATA_DIR "$work/consumer/consumer")
echo "consumer: $out"
case "$out" in
  *" converged "*) ;;
  *) echo "install_test: the consumer did not converge"; exit 1 ;;
esac

# The installed program, from an unrelated directory: it finds its models under the prefix.
mkdir -p "$work/elsewhere"
cd "$work/elsewhere"
env -u EPINET_DATA_DIR "$prefix/bin/epinet" --version
env -u EPINET_DATA_DIR "$prefix/bin/epinet" learn --plant pointmass --backend mujoco --out run --quiet
python3 - "$prefix" run <<'PY'
import json, sys
prefix, run = sys.argv[1], sys.argv[2]
res = json.load(open(run + "/result.json"))
prob = json.load(open(run + "/problem.json"))
model = prob["mujoco"]["model"]
assert res["status"] == "converged", res["status"]
assert res["version"] and res["git_commit"], "provenance missing"
assert model.startswith(prefix + "/share/epinet/models/"), "model not from the prefix: " + model
print("installed epinet: converged, model from", model)
PY
# EPINET_DATA_DIR overrides the location; a wrong one is a clear error (exit 2).
set +e
msg=$(EPINET_DATA_DIR=$work/nowhere "$prefix/bin/epinet" learn --plant cartpole --backend mujoco --out run2 2>&1)
rc=$?
set -e
[ "$rc" = 2 ] || { echo "install_test: bad EPINET_DATA_DIR gave exit $rc: $msg"; exit 1; }
[ ! -e run2 ] || { echo "install_test: bad EPINET_DATA_DIR wrote output"; exit 1; }
echo "install_test: passed"
