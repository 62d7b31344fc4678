#!/usr/bin/env bash
# Installs everything hyperrl needs from Debian's archive. Idempotent and non-interactive; run as root.
# Nothing is downloaded from anywhere else.
set -euo pipefail

pkgs=(
  build-essential cmake ninja-build ccache
  libtorch-dev libeigen3-dev libyaml-cpp-dev libspdlog-dev libcli11-dev catch2
  zlib1g-dev                   # inflates TorchScript's code records to check their CRC-32 (core/archive.h)
  libopenblas0-serial          # serial OpenBLAS: ~5x faster GEMM than netlib; never the pthread build with torch threads
  libopenblas0-pthread         # thread-safe build, for the tests that run two ranks in one process (test/CMakeLists.txt)
  python3-torch python3-matplotlib python3-numpy python3-yaml
  python3-cloudpickle         # Stable-Baselines3 imports it (the optional SB3 tests, docs/python.md)
  clang-format
  pybind11-dev python3-dev     # the Python module (docs/python.md); CMake skips it without them
  clang-14 libclang-rt-14-dev  # libFuzzer targets (tools/fuzz.sh, docs/hardening.md)
  libgloo-dev                  # Gloo's headers, which LibTorch's c10d headers include (docs/distributed.md)
  slurm-wlm                    # slurmctld/slurmd/sbatch for the one-node cluster test (tools/slurm_local.sh)
  gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm  # the C export on a Cortex-M4F (test export.cortex_m)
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

# The BLAS that torch calls is whatever libblas.so.3 the alternatives select. python3-numpy or
# python3-torch can pull in libopenblas0-pthread, whose priority (100) beats the serial build's
# (90): select the serial one explicitly (hyperrl also sets one OpenBLAS thread at start, and
# `hyperrl bench` prints the BLAS it runs).
arch=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
for lib in libblas.so.3 liblapack.so.3 libopenblas.so.0; do
  serial=/usr/lib/$arch/openblas-serial/$lib
  if [ -e "$serial" ]; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO update-alternatives --set "$lib-$arch" "$serial" > /dev/null ||
      echo "install_deps: warning: could not select $serial for $lib" >&2
  fi
done
echo "install_deps: libblas.so.3 -> $(readlink -f /usr/lib/$arch/libblas.so.3)"
