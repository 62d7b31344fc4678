#!/usr/bin/env bash
# tools/sanitize.sh asan|tsan [ctest args...]: builds and runs a sanitizer suite (docs/hardening.md).
#   asan  AddressSanitizer + UndefinedBehaviorSanitizer (GCC), the whole default suite except the
#         tests that load hyperrl into another program (the Python module into Debian's python3,
#         the installed package into a consumer build), which an instrumented build cannot serve.
#   tsan  ThreadSanitizer (GCC) on the plain tests (core, config, sim, env: the thread pool and the
#         batched env); LibTorch is not instrumented, so its tests would report its own threads.
#         Then the Python module's tests (two Python threads on one env among them) with the
#         instrumented module, libtsan preloaded into Debian's python3.
# Any sanitizer report fails the test that made it (halt_on_error / exitcode).
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:?usage: tools/sanitize.sh asan|tsan [ctest args...]}
shift
# -Werror stays with the release build: GCC's -Wmaybe-uninitialized fires inside Eigen's AVX-512
# intrinsics under -fsanitize (not our code).
cxxflags=${CXXFLAGS:-}
export CXXFLAGS="${cxxflags//-Werror/}"
case "$kind" in
  asan)
    cmake --preset asan > /dev/null
    cmake --build build-asan -j2
    export ASAN_OPTIONS=halt_on_error=1:detect_leaks=0:abort_on_error=0
    export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
    ctest --test-dir build-asan -LE 'slow|cluster' -E '^(python|package)\.' --output-on-failure "$@"
    ;;
  tsan)
    cmake --preset tsan > /dev/null
    cmake --build build-tsan -j2 --target hyperrl_tests hyperrl_python
    export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
    ctest --test-dir build-tsan -R '^fast\.' --output-on-failure "$@"
    # the interpreter is not instrumented (its own threads meet only through the GIL's mutex,
    # which TSan's interceptors see); report_signal_unsafe: CPython's signal handling
    TSAN_OPTIONS=$TSAN_OPTIONS:report_signal_unsafe=0 LD_PRELOAD="$(gcc -print-file-name=libtsan.so)" \
      /usr/bin/python3 test/python/test_module.py build-tsan/python build/src/cli/hyperrl "$PWD"
    ;;
  *) echo "tools/sanitize.sh: unknown suite '$kind' (asan or tsan)" >&2; exit 2 ;;
esac
