#!/usr/bin/env bash
# The C export (hyperrl export --format c, docs/deployment.md) of every shipped policy, compiled
# with -std=c99 -Wall -Wextra -Werror -pedantic, against Python's TorchScript forward of the same
# policy's .pt (python3-torch, not hyperrl's code): 10 000 random observations with random failure
# vectors plus every failure-grid entry; max |action difference| <= 1e-5.
set -u
source "$(dirname "$0")/../cli/common.sh"
py=/usr/bin/python3
cc=${CC_FOR_TEST:-cc}
command -v "$cc" > /dev/null || { echo "c_export: no C compiler ($cc)"; exit 1; }
"$py" - "$tmp/inputs.bin" <<'PY'
import sys
import numpy as np
rng = np.random.default_rng(20261222)
rows = []
for _ in range(10000):                      # random observations and failure vectors
    lam = np.zeros(6, np.float32)
    f = rng.integers(0, 4)
    if f < 3:
        lam[2 * f], lam[2 * f + 1] = 1.0, rng.uniform(-1, 1)
    rows.append((rng.uniform(-1, 1, 34).astype(np.float32), lam))
for f in range(3):                          # the failure grid: every surface and deflection
    for v in np.linspace(-1, 1, 17):
        lam = np.zeros(6, np.float32)
        lam[2 * f], lam[2 * f + 1] = 1.0, v
        for _ in range(4):
            rows.append((rng.uniform(-1, 1, 34).astype(np.float32), lam))
with open(sys.argv[1], "wb") as out:
    for o, l in rows:
        out.write(o.tobytes() + l.tobytes())
PY
for v in mlp film film_hc lora8 lora16 lora16_hc lora32 lora48 lora64; do
  n=$((n + 1))
  d=$tmp/$v
  if ! "$bin" export "$src/models/$v.weights" --format c --prefix pol --out "$d" > "$tmp/$v.log" 2>&1; then
    echo "FAIL $v: export"; cat "$tmp/$v.log"; fail=$((fail + 1)); continue
  fi
  if ! "$cc" -std=c99 -Wall -Wextra -Werror -pedantic -O2 -I"$d" "$src/test/export/c_driver.c" \
    "$d/pol.c" -lm -o "$d/driver" 2> "$tmp/$v.cc"; then
    echo "FAIL $v: compile"; cat "$tmp/$v.cc"; fail=$((fail + 1)); continue
  fi
  if ! "$d/driver" < "$tmp/inputs.bin" > "$d/actions.bin"; then
    echo "FAIL $v: the driver's own checks"; fail=$((fail + 1)); continue
  fi
  if "$py" - "$src/models/$v.pt" "$tmp/inputs.bin" "$d/actions.bin" <<'PY'
import sys
import numpy as np
import torch
m = torch.jit.load(sys.argv[1])
x = np.fromfile(sys.argv[2], np.float32).reshape(-1, 40)
c = np.fromfile(sys.argv[3], np.float32).reshape(-1, 4)
with torch.no_grad():
    t = m.forward(torch.from_numpy(x[:, :34].copy()), torch.from_numpy(x[:, 34:].copy())).numpy()
diff = float(np.abs(t - c).max())
print(f"{len(x)} rows, max |C - TorchScript| = {diff:.2e}")
sys.exit(0 if diff <= 1e-5 else 1)
PY
  then
    echo "ok   $v"
  else
    echo "FAIL $v: the C actions differ from the TorchScript ones"; fail=$((fail + 1))
  fi
done
finish
