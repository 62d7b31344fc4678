#!/usr/bin/env bash
# The C export on the target class of processor (docs/deployment.md): every shipped policy
# cross-compiled for a Cortex-M4F (-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard, newlib with
# semihosting) and run in QEMU's mps2-an386 (a Cortex-M4 board), its actions on 64 fixed inputs
# against the same program built for this host (max |difference| <= 1e-5: the two libms' tanhf
# may differ in the last bit); prints the image's and the policy's own flash and RAM. Exits 77
# (CTest: skipped) without gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm.
set -u
source "$(dirname "$0")/../cli/common.sh"
here=$src/test/export/cortex_m
for t in arm-none-eabi-gcc arm-none-eabi-size qemu-system-arm; do
  command -v $t > /dev/null || { echo "cortex_m: skipped, $t is missing (tools/install_deps.sh installs it)"; exit 77; }
done
arm=(arm-none-eabi-gcc -O2 -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
/usr/bin/python3 - "$tmp/inputs.h" <<'PY'
import sys
import numpy as np
rng = np.random.default_rng(424242)
rows = []
for r in range(64):
    lam = np.zeros(6, np.float32)
    if r % 4:
        f = r % 4 - 1
        lam[2 * f], lam[2 * f + 1] = 1.0, rng.uniform(-1, 1)
    rows.append(np.concatenate([rng.uniform(-1, 1, 34).astype(np.float32), lam]))
with open(sys.argv[1], "w") as out:
    out.write(f"#define N_ROWS {len(rows)}\nstatic const float INPUTS[{len(rows)}][40] = {{\n")
    for row in rows:
        out.write("  {" + ", ".join(f"{float(v):.9e}f" for v in row) + "},\n")
    out.write("};\n")
PY
printf '| policy | image flash (text + data), B | image RAM (data + bss), B | policy flash, B | policy static RAM, B | pol_act stack, B | instructions per call |\n|---|---:|---:|---:|---:|---:|---:|\n' > "$tmp/sizes.md"
for v in mlp film film_hc lora8 lora16 lora16_hc lora32 lora48 lora64; do
  n=$((n + 1))
  d=$tmp/$v
  "$bin" export "$src/models/$v.weights" --format c --prefix pol --out "$d" > /dev/null 2>&1 ||
    { echo "FAIL $v: export"; fail=$((fail + 1)); continue; }
  if ! { "${arm[@]}" -std=c99 -Wall -Wextra -Werror -pedantic -fstack-usage -c "$d/pol.c" -o "$d/pol.o" &&
    "${arm[@]}" -std=gnu99 -DCORTEX_M -Wall -Wextra -Werror -I"$d" -I"$tmp" -c "$here/main.c" -o "$d/main.o" &&
    "${arm[@]}" -std=gnu99 -Wall -Wextra -Werror -c "$here/startup.c" -o "$d/startup.o" &&
    "${arm[@]}" --specs=rdimon.specs -nostartfiles -T "$here/mps2_an386.ld" "$d/startup.o" \
      "$d/main.o" "$d/pol.o" -lm -o "$d/pol.elf"; } > "$d/cc.log" 2>&1; then
    echo "FAIL $v: cross-compile"; cat "$d/cc.log"; fail=$((fail + 1)); continue
  fi
  cc -std=c99 -O2 -I"$d" -I"$tmp" "$here/main.c" "$d/pol.c" -lm -o "$d/host" && "$d/host" > "$d/host.txt"
  timeout 120 qemu-system-arm -M mps2-an386 -icount shift=0 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -kernel "$d/pol.elf" > "$d/m4.txt" 2> "$d/qemu.log"
  rc=$?
  read -r it id ib _ < <(arm-none-eabi-size "$d/pol.elf" | tail -1)
  read -r pt pd pb _ < <(arm-none-eabi-size "$d/pol.o" | tail -1)
  # the deepest call chain, pol_act -> pol_main or pol_condition -> pol_dense, from GCC's
  # -fstack-usage (a function inlined into its caller has no line; a clone keeps its name as prefix)
  su() { awk -v f="$1" '{ n = $1; sub(/.*:/, "", n); sub(/\..*/, "", n); if (n == f && $2 > m) m = $2 } END { print m + 0 }' "$d/pol.su"; }
  sm=$(su pol_main) sc=$(su pol_condition)
  stack=$(( $(su pol_act) + $(su pol_dense) + (sm > sc ? sm : sc) ))
  ipc=$(sed -n 's/^instructions per call \([0-9]*\).*/\1/p' "$d/m4.txt")
  echo "| $v | $((it + id)) | $((id + ib)) | $((pt + pd)) | $((pd + pb)) | $stack | ${ipc:-?} |" >> "$tmp/sizes.md"
  grep -h '^instructions' "$d/m4.txt"
  if [ "$rc" -eq 0 ] && /usr/bin/python3 - "$d/host.txt" "$d/m4.txt" <<'PY'
import struct, sys
def rows(p):
    lines = open(p).read().split("\n")
    assert "done 0" in lines, f"{p}: no clean end"
    return [[struct.unpack("<f", bytes.fromhex(w)[::-1])[0] for w in l.split()] for l in lines if len(l.split()) == 4]
h, m = rows(sys.argv[1]), rows(sys.argv[2])
assert len(h) == len(m) == 64, (len(h), len(m))
diff = max(abs(a - b) for rh, rm in zip(h, m) for a, b in zip(rh, rm))
same = sum(a == b for rh, rm in zip(h, m) for a, b in zip(rh, rm))
print(f"64 rows on the Cortex-M4F: max |M4 - host| = {diff:.2e}, {same}/256 bit-identical")
sys.exit(0 if diff <= 1e-5 else 1)
PY
  then
    echo "ok   $v"
  else
    echo "FAIL $v: QEMU exit $rc or the actions differ"; tail -3 "$d/qemu.log"; fail=$((fail + 1))
  fi
done
cat "$tmp/sizes.md"
finish
