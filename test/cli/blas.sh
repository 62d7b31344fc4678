#!/usr/bin/env bash
# The BLAS a user really runs: after tools/install_deps.sh, torch's libblas.so.3 is the
# serial OpenBLAS, with one thread, and `hyperrl bench` says so. Fails on a machine whose
# alternatives select the pthread build (run tools/install_deps.sh) or a non-OpenBLAS BLAS.
set -u
bin=$1
line=$(OPENBLAS_NUM_THREADS=4 "$bin" bench env --envs 8 --steps 1 --warmup 0 | grep '^BLAS: ')
echo "$line"
grep -q 'SINGLE_THREADED' <<<"$line" || { echo "FAIL: not the serial OpenBLAS"; exit 1; }
grep -q 'openblas-serial/' <<<"$line" || { echo "FAIL: libblas.so.3 is not openblas-serial"; exit 1; }
grep -q ', 1 thread$' <<<"$line" || { echo "FAIL: OpenBLAS does not run one thread"; exit 1; }
echo "ok   serial OpenBLAS, 1 thread"
