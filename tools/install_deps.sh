#!/usr/bin/env bash
# Installs everything hyperrl needs from Debian's archive. Idempotent and non-interactive; run as root.
# Nothing is downloaded from anywhere else.
set -euo pipefail

pkgs=(
  build-essential cmake ninja-build ccache
  libtorch-dev libeigen3-dev libyaml-cpp-dev libspdlog-dev libcli11-dev catch2
  libopenblas0-serial          # serial OpenBLAS: ~5x faster GEMM than netlib; never the pthread build with torch threads
  python3-torch python3-matplotlib python3-numpy python3-yaml
  clang-format
  pybind11-dev python3-dev     # the Python module (docs/python.md); CMake skips it without them
)

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#pkgs[@]} packages already installed"
else
  echo "install_deps: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The pthread OpenBLAS oversubscribes with torch intra-op threads; warn if it would win the alternative.
if dpkg-query -W -f='${Status}' libopenblas0-pthread 2>/dev/null | grep -q "install ok installed"; then
  echo "install_deps: warning: libopenblas0-pthread is installed; hyperrl sets OPENBLAS_NUM_THREADS=1 at start" >&2
fi
