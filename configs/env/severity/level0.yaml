# Failure severity, level 0 of 3 (docs/model.md §5, "Failure-severity levels"): the shipped
# configuration, unchanged. Each level is an overlay of configs/env/default.yaml; train on it with
# `tools/reproduce_paper.sh --env configs/env/severity/levelK.yaml` (its keys go to training as
# --set, the file to every evaluation) and evaluate with `hyperrl eval --env` on the same file.
env: {}
