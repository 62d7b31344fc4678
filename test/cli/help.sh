#!/usr/bin/env bash
# `hyperrl --help` lists the subcommands; `--version` prints the version.
set -eu
bin=$1
help=$("$bin" --help)
for sub in config train eval report export fly info trim bench turbulence simulate; do
  grep -qE "^\s+$sub\b" <<<"$help" || { echo "subcommand '$sub' missing from --help"; exit 1; }
done
"$bin" --version | grep -qE '^hyperrl [0-9]+\.[0-9]+\.[0-9]+$'
echo "1 passed, 0 failed"
