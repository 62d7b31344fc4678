#!/usr/bin/python3
"""tools/env_sets.py FILE: the env: section of an environment YAML file (configs/env/*.yaml) as
`env.a.b=value` overrides, one per line, for commands that take --set but not --env (`hyperrl
train`). Lists are written in YAML flow form. The file stays the one home of its values."""
import sys

import yaml


def leaves(prefix, node):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(f"{prefix}.{k}", v)
    elif isinstance(node, list):
        yield prefix, "[" + ", ".join(str(x) for x in node) + "]"
    elif isinstance(node, bool):
        yield prefix, "true" if node else "false"
    else:
        yield prefix, str(node)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: tools/env_sets.py FILE")
    try:
        with open(sys.argv[1]) as f:
            doc = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as e:
        sys.exit(f"env_sets: {sys.argv[1]}: {e}")
    if not isinstance(doc, dict) or not isinstance(doc.get("env", {}), dict):
        sys.exit(f"env_sets: {sys.argv[1]}: no env: section")
    for key, value in leaves("env", doc.get("env") or {}):
        print(f"{key}={value}")


if __name__ == "__main__":
    main()
