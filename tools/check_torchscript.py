#!/usr/bin/python3
"""Cross-checks an exported hyperrl actor from Python (Debian's /usr/bin/python3 with python3-torch).

Loads POLICY.pt with torch.jit.load and compares its actions with the ones the C++ side computed
(--io FILE.json: {"obs": [[...]], "lam": [[...]], "expected": [[...]]}). Independently of TorchScript,
it re-implements the forward in numpy (float64) from the plain weights file and the JSON description
written beside the module (POLICY.json, POLICY.weights.bin), following the equations in that JSON,
and compares again. It also checks hyperrl's content seal with Python's own zipfile (every record's
CRC-32) and hashlib (the SHA-256 in the archive comment over every byte before it). Exit status 0
when all agree within the tolerances, 1 otherwise.

usage: /usr/bin/python3 tools/check_torchscript.py POLICY.pt --io IO.json [--tol 1e-6] [--tol-plain 1e-5]
"""
import argparse
import hashlib
import json
import os
import sys

import numpy as np
import torch
import zipfile

SEAL = b"hyperrl-sha256:"


def seal_ok(path):
    """True when every record's CRC-32 holds and the archive comment is the SHA-256 of the rest."""
    with open(path, "rb") as f:
        data = f.read()
    with zipfile.ZipFile(path) as z:
        if z.testzip() is not None or not z.comment.startswith(SEAL):
            return False
        comment = z.comment
    body = data[:len(data) - len(comment)]
    return data.endswith(comment) and hashlib.sha256(body).hexdigest().encode() == comment[len(SEAL):]


def plain_forward(desc, blob, obs, lam):
    """The actor of desc (hyperrl-actor-v1) in numpy float64, from the tensor table and raw bytes."""
    t = {}
    for e in desc["tensors"]:
        n = int(np.prod(e["shape"])) if e["shape"] else 1
        a = np.frombuffer(blob, dtype="<f4", count=n, offset=e["offset_bytes"])
        t[e["name"]] = a.reshape(e["shape"]).astype(np.float64)
    kind, hidden = desc["kind"], desc["hidden"]
    obs = np.asarray(obs, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    lin = lambda x, n: x @ t[n + "_w"].T + t[n + "_b"]
    if kind == "mlp":
        h = np.concatenate([obs, lam], axis=1) if desc["dims"]["lam"] > 0 else obs
    else:
        z = np.tanh(lin(np.tanh(lin(lam, "t0")), "t1"))
        m = lin(z, "head")
        h = obs
    off = 0
    for l, w in enumerate(hidden):
        y = lin(h, "l%d" % l)
        if kind == "film":
            s = 1.0 + 0.1 * m[:, off:off + w]
            sh = 0.1 * m[:, off + w:off + 2 * w]
            y = s * y + sh
            off += 2 * w
        elif kind == "lora":
            r = desc["lora_rank"]
            rr = m[:, off:off + r] / r
            y = y + ((h @ t["l%d_v" % l]) * rr) @ t["l%d_u" % l].T
            off += r
        h = np.tanh(y)
    mean = lin(h, "out")
    # a squashed Gaussian acts with tanh of its mean (written since the option exists)
    return np.tanh(mean) if desc.get("action_squash", "none") == "tanh" else mean


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("policy")
    ap.add_argument("--io", required=True)
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--tol-plain", type=float, default=1e-5)
    a = ap.parse_args()

    with open(a.io) as f:
        io = json.load(f)
    obs = torch.tensor(io["obs"], dtype=torch.float32)
    lam = torch.tensor(io["lam"], dtype=torch.float32)
    expected = np.asarray(io["expected"], dtype=np.float64)

    m = torch.jit.load(a.policy)
    with torch.no_grad():
        got = m(obs, lam).double().numpy()
    d_ts = float(np.max(np.abs(got - expected)))

    stem = os.path.splitext(a.policy)[0]
    with open(stem + ".json") as f:
        desc = json.load(f)
    with open(stem + ".weights.bin", "rb") as f:
        blob = f.read()
    plain = plain_forward(desc, blob, io["obs"], io["lam"])
    d_plain = float(np.max(np.abs(plain - expected)))

    attrs_ok = (m.architecture == desc["architecture"] and list(m.obs_names) == desc["observation"]["names"]
                and len(m.action_scales) == desc["dims"]["act"] and m.obs_dim == desc["dims"]["obs"])
    sealed = seal_ok(a.policy)
    ok = d_ts <= a.tol and d_plain <= a.tol_plain and attrs_ok and sealed
    print("%s: %s torch.jit.load max|diff| %.3g (tol %.1g), numpy from weights.bin %.3g (tol %.1g), "
          "attributes %s, seal %s -> %s" % (os.path.basename(a.policy), desc["architecture"], d_ts, a.tol,
                                            d_plain, a.tol_plain, "ok" if attrs_ok else "MISMATCH",
                                            "ok" if sealed else "BAD", "ok" if ok else "FAIL"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
