#!/usr/bin/env bash
# tools/launch_local.sh NPROC COMMAND [ARG...]: runs NPROC copies of COMMAND on this machine as the
# ranks of one data-parallel world over loopback, the way torchrun does: each gets RANK,
# LOCAL_RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT (a free port unless MASTER_PORT is set).
#
#   tools/launch_local.sh 2 build/src/cli/hyperrl train experiments/mlp.yaml --set run.threads=1
#
# Ctrl-C or SIGTERM is passed to every rank (each finishes its iteration and checkpoints). When a
# rank fails, the others normally end on their own at once (they lose its connection); any still
# running after HYPERRL_LAUNCH_GRACE seconds (default 30) is stopped. The exit status is the first
# failing rank's, else 0. docs/distributed.md.
set -uo pipefail

if [ $# -lt 2 ] || ! [[ "$1" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: $0 NPROC COMMAND [ARG...]   (NPROC >= 1)" >&2
  exit 2
fi
nproc=$1
shift
grace=${HYPERRL_LAUNCH_GRACE:-30}

free_port() {
  # the kernel's choice of a free port, released at once (a race only with another launcher)
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

export MASTER_ADDR=${MASTER_ADDR:-127.0.0.1}
export MASTER_PORT=${MASTER_PORT:-$(free_port)}
export WORLD_SIZE=$nproc

pids=()
for ((r = 0; r < nproc; r++)); do
  RANK=$r LOCAL_RANK=$r "$@" &
  pids+=($!)
done

forward() {
  for p in "${pids[@]}"; do kill -s "$1" "$p" 2> /dev/null; done
}
trap 'forward INT' INT
trap 'forward TERM' TERM

status=0
failed_at=""
alive=$nproc
declare -A done_pid=()
while [ "$alive" -gt 0 ]; do
  for i in "${!pids[@]}"; do
    p=${pids[$i]}
    [ -n "${done_pid[$p]:-}" ] && continue
    if ! kill -0 "$p" 2> /dev/null; then
      wait "$p"
      rc=$?
      done_pid[$p]=1
      alive=$((alive - 1))
      if [ "$rc" -ne 0 ] && [ "$status" -eq 0 ]; then
        status=$rc
        failed_at=$SECONDS
        echo "launch_local: rank $i exited with status $rc" >&2
      fi
    fi
  done
  if [ -n "$failed_at" ] && [ "$alive" -gt 0 ] && [ $((SECONDS - failed_at)) -ge "$grace" ]; then
    echo "launch_local: stopping the $alive rank(s) still running ${grace} s after the failure" >&2
    forward KILL
  fi
  [ "$alive" -gt 0 ] && sleep 0.2
done
exit "$status"
