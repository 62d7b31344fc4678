#!/usr/bin/env bash
# The installable package (docs/cmake_package.md): `cmake --install` into a temporary prefix, then a
# project outside the tree (test/cmake_consumer) configures against it with find_package(hyperrl),
# builds and runs; the installed binary and Python module run from outside the source tree.
# usage: cmake_consumer.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
B=$1
S=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
P=$T/prefix
cmake --install "$B" --prefix "$P" > "$T/install.log"
for f in bin/hyperrl lib/cmake/hyperrl/hyperrlConfig.cmake lib/cmake/hyperrl/hyperrlTargets.cmake \
         include/hyperrl/sim/trim.h include/hyperrl/core/version.h lib/libhyperrl_sim.a \
         share/hyperrl/configs/aircraft/cz150_surrogate.yaml share/hyperrl/models/film_hc.pt; do
  [ -e "$P/$f" ] || { echo "cmake_consumer: $f was not installed"; exit 1; }
done
# a user's build has no -Werror of ours (CI exports it for hyperrl's own code)
if ! env -u CXXFLAGS cmake -S "$S/test/cmake_consumer" -B "$T/build" -G Ninja \
     -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$P" > "$T/configure.log" 2>&1; then
  cat "$T/configure.log"
  exit 1
fi
cmake --build "$T/build" > "$T/build.log" 2>&1 || { cat "$T/build.log"; exit 1; }
"$T/build/consumer"
cd "$T"
HYPERRL_DATA_DIR="$P/share/hyperrl" "$P/bin/hyperrl" trim --aircraft configs/aircraft/cz150_surrogate.yaml --airspeed 21 | grep -q '^residual: '
echo "installed hyperrl trim: ok"
if compgen -G "$P/lib/python3/dist-packages/hyperrl/_hyperrl*.so" > /dev/null; then
  PYTHONPATH="$P/lib/python3/dist-packages" HYPERRL_DATA_DIR="$P/share/hyperrl" /usr/bin/python3 -c \
    "import hyperrl; e = hyperrl.FlightVecEnv(2); o, _ = e.reset(); assert o.shape == (2, 34); print('installed Python module: ok')"
fi
