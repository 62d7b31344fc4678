#!/usr/bin/python3
"""Extracts the sim goldens from the CZ-150 surrogate report (its Markdown source, given as the
argument; the report is not part of the repository, see test/data/sim/README.md).

The report's numbers come from its independent Python reference model (Appendix A); this script
only copies them into CSV form. Usage: test/data/sim/extract_goldens.py REPORT.md
"""
import ast
import csv
import os
import re
import sys

if len(sys.argv) != 2:
    sys.exit("usage: extract_goldens.py REPORT.md  (the CZ-150 surrogate report's Markdown source)")
md = open(sys.argv[1]).read()
out = os.path.dirname(os.path.abspath(__file__))

# §5.1 trim grid CSV, verbatim
grid = md.split("### 5.1")[1].split("```csv")[1].split("```")[0].strip()
open(os.path.join(out, "cz150_trim_grid.csv"), "w").write(grid + "\n")

# §5.2 force/derivative vectors -> long format: case,quantity,index,value
sec = md.split("### 5.2")[1].split("```text")[1].split("```")[0]
rows = []
def lst(s):
    return [None if v is None else float(v) for v in ast.literal_eval(s)]
for block in sec.split("### case ")[1:]:
    name = block.split("\n")[0].strip()
    def grab(key, text=block):
        m = re.search(re.escape(key) + r"\s*=\s*(\[[^\]]*\]|\([^\)]*\))", text)
        return m.group(1)
    vals = {
        "x": lst(grab("x")), "act": lst(grab("act")), "cmd": lst(grab("cmd [dE,dA,dR,n]")),
        "wind": lst(grab("wind_I")), "dC": lst(grab("dC")),
        "F": lst(grab("F")), "M": lst(grab("M")), "xdot": lst(grab("xdot")),
        "C": lst(grab("(aero, incl. dC, excl. prop)")),
    }
    st = ast.literal_eval(grab("stuck (Ar,Al,R)"))
    vals["stuck_ArAlR"] = [float("nan") if v is None else float(v) for v in st]
    m = re.search(r"Va alpha beta = (\S+) (\S+) (\S+)\s+T Q = (\S+) (\S+)\s+Jinv = (\S+)", block)
    vals["air"] = [float(v) for v in m.groups()]  # Va, alpha, beta, T, Q, Jinv
    for q, v in vals.items():
        for i, x in enumerate(v):
            rows.append((name, q, i, repr(x)))
with open(os.path.join(out, "cz150_vectors.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["case", "quantity", "index", "value"])
    w.writerows(rows)

# §5.3 RK4 trajectories: final states
sec = md.split("### 5.3")[1].split("```text")[1].split("```")[0]
with open(os.path.join(out, "cz150_rk4.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["trajectory", "index", "value"])
    for name, block in zip(["A_dE_step_25", "B_held_50"], sec.split("### RK4:")[1:]):
        x = ast.literal_eval(block.split("X(")[1].split("=", 1)[1].strip())
        for i, v in enumerate(x):
            w.writerow([name, i, v])

# §4.5 stuck-surface level trims (4-5 decimals as printed), required lambda set only
sec = md.split("### 4.5")[1].split("Reading the table")[0]
with open(os.path.join(out, "cz150_stuck_level.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["surface", "lambda", "beta_deg", "phi_deg", "dE", "dAl", "dAr", "dR", "n"])
    for line in sec.splitlines():
        c = [s.strip() for s in line.strip().strip("|").split("|")]
        if len(c) < 12 or c[0] not in ("right aileron", "left aileron", "rudder"):
            continue
        lam = float(c[1])
        if abs(lam) > 0.5:
            continue
        w.writerow([c[0].replace(" ", "_"), lam, c[3], c[4], c[5], c[6], c[7], c[8], c[9]])
# §4.2 markdown trim table (the rows `hyperrl trim --grid` must reproduce)
sec = md.split("### 4.2")[1].split("The full-precision version")[0]
lines = [l for l in sec.splitlines() if l.startswith("| ") and l[2:3] in "-0123456789" and "---" not in l]
open(os.path.join(out, "cz150_trim_table.md"), "w").write("\n".join(lines) + "\n")
print("written to", out)
