#!/usr/bin/env python3
"""The tables of docs/RESULTS.md, written from the committed per-episode data.

  tools/results_tables.py write   rewrite every generated block of docs/RESULTS.md, and Fig. 2's
                                  data, from docs/results/data/
  tools/results_tables.py check   the same, but only compare: exit 1 naming each table that
                                  differs from its data (CTest docs.results_tables)

Data (docs/results/data/, written by the commands in RESULTS.md "Reproduce"):
  episodes.csv.gz   `hyperrl eval models/*.pt autopilot autopilot_lambda --protocol
                    static,flutter,nominal --episodes 1000`: one row per episode and policy or
                    built-in controller (the reported sets, env.eval_seed 20240601)
  table1.csv        the same evaluation's own Table I (C++, src/eval/metrics.cpp); `check`
                    re-derives it here, independently, from the episodes
  lipschitz.csv     `hyperrl report` of the shipped weights: the actor's Lipschitz bounds
  table4.csv        parameter counts, FLOPs and seconds per iteration (RESULTS.md, Table IV)
  study_10seeds_episodes.csv.gz
                    the 90 study runs (nine variants x 10 seeds) on the reported sets
  severity_level{0,1,2,3}_episodes.csv.gz, severity_level{0,1,2,3}_fast_flutter_episodes.csv.gz
                    the failure-severity map's runs (tools/severity_map.sh; level 0: the study's
                    MLP, FiLM + HC and LoRA 64 seeds 1-5 as the map measured them, at the rate
                    weights [1, 1, 1, 10] of their training): its table is tools/severity_map.py's
                    over these files

A generated block in a Markdown file sits between `<!-- generated: NAME -->` and
`<!-- end: NAME -->`; everything outside the markers is prose. Statistics: means over the episodes
with a finite MaxPE, SD with n - 1, "lost" = MaxPE > 25 m (the training termination), intervals
are 95 % percentile bootstraps over episodes (2000 resamples, numpy PCG64 seed 1).
"""
import csv
import gzip
import io
import math
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "docs", "results", "data")
POLICIES = ["mlp", "film", "film_hc", "lora8", "lora16", "lora16_hc", "lora32", "lora48", "lora64"]
# the built-in classical controllers fly the same episodes (docs/autopilot.md)
CONTROLLERS = POLICIES + ["autopilot", "autopilot_lambda"]
ACTUATORS = ["right_aileron", "left_aileron", "rudder"]
LOST_M = 25.0


def read_episodes(path):
    with gzip.open(path, "rt", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r["mpe"] = float(r["mpe"])
        r["maxpe"] = float(r["maxpe"])
        r["departed"] = r["departed"] == "1"
        r["diverged"] = r["diverged"] == "1"
    return rows


class Cell:
    """The statistics of one group of episodes."""

    def __init__(self, rows):
        scored = [r for r in rows if math.isfinite(r["maxpe"])]
        self.n = len(rows)
        self.maxpe = [r["maxpe"] for r in scored]
        self.mpe_mean = sum(r["mpe"] for r in scored) / len(scored) if scored else float("nan")
        self.maxpe_mean = sum(self.maxpe) / len(scored) if scored else float("nan")
        self.worst = max(self.maxpe) if scored else float("nan")
        m = self.maxpe_mean
        self.sd = math.sqrt(sum((x - m) ** 2 for x in self.maxpe) / (len(scored) - 1)) if len(scored) > 1 else 0.0
        self.diverged = sum(r["diverged"] for r in rows)
        self.departed = sum(r["departed"] for r in rows)
        self.ground = sum(r["cause"] == "ground" for r in rows)
        self.lost = sum(x > LOST_M for x in self.maxpe) + sum(not math.isfinite(r["maxpe"]) for r in rows)


def group(rows, policy, protocol, actuator=None):
    return Cell([r for r in rows if r["policy"] == policy and r["protocol"] == protocol
                 and (actuator is None or r["actuator"] == actuator)])


def f2(v):
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.2f}"


def per1000(k, n):
    return f"{1000.0 * k / n:.1f}" if n else "–"


def bootstrap_mean(values, resamples=2000, seed=1):
    import numpy as np
    x = np.asarray(values, dtype=np.float64)
    rng = np.random.Generator(np.random.PCG64(seed))
    idx = rng.integers(0, len(x), size=(resamples, len(x)))
    means = x[idx].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(lo), float(hi)


def table_summary(rows, policies):
    """All actuators pooled, per protocol: the headline table."""
    out = ["| policy | static mean MPE | static mean MaxPE [95 %] | static worst | static lost /1000 | "
           "flutter mean MPE | flutter mean MaxPE [95 %] | flutter worst | flutter lost /1000 | "
           "nominal mean MPE | nominal worst | nominal lost /1000 | departures s / f / n | ground s / f / n |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p in policies:
        c = {proto: group(rows, p, proto) for proto in ("static", "flutter", "nominal")}
        cells = [p]
        for proto in ("static", "flutter"):
            x = c[proto]
            lo, hi = bootstrap_mean(x.maxpe)
            cells += [f2(x.mpe_mean), f"{x.maxpe_mean:.2f} [{lo:.2f}, {hi:.2f}]", f"{x.worst:.1f}",
                      per1000(x.lost, x.n)]
        x = c["nominal"]
        cells += [f2(x.mpe_mean), f"{x.worst:.1f}", per1000(x.lost, x.n)]
        cells += [" / ".join(str(c[k].departed) for k in ("static", "flutter", "nominal")),
                  " / ".join(str(c[k].ground) for k in ("static", "flutter", "nominal"))]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def table1(rows, policies):
    """The paper's Table I per actuator (MPE, MaxPE, WC, SD) plus departures, ground contacts, lost."""
    out = ["| policy | actuator | static MPE | static MaxPE | static WC | static SD | static dep. | static gnd | "
           "static lost | flutter MPE | flutter MaxPE | flutter WC | flutter SD | flutter dep. | flutter gnd | "
           "flutter lost |",
           "|---|---|" + "---:|" * 14]
    for p in policies:
        for a in ACTUATORS:
            cells = [p, a]
            for proto in ("static", "flutter"):
                x = group(rows, p, proto, a)
                cells += [f2(x.mpe_mean), f2(x.maxpe_mean), f2(x.worst), f2(x.sd), str(x.departed),
                          str(x.ground), f"{x.lost}/{x.n}"]
            out.append("| " + " | ".join(cells) + " |")
    out += ["", "| policy | nominal MPE | nominal MaxPE | nominal WC | nominal SD | nominal dep. | nominal gnd | "
            "nominal lost |", "|---|" + "---:|" * 7]
    for p in policies:
        x = group(rows, p, "nominal")
        out.append("| " + " | ".join([p, f2(x.mpe_mean), f2(x.maxpe_mean), f2(x.worst), f2(x.sd),
                                      str(x.departed), str(x.ground), f"{x.lost}/{x.n}"]) + " |")
    return "\n".join(out)


def rudder_rows(rows, policies, extra=None):
    out = []
    for p in policies:
        s, f = group(rows, p, "static", "rudder"), group(rows, p, "flutter", "rudder")
        cells = [p, f2(s.mpe_mean), f2(s.maxpe_mean), f2(s.worst), f2(f.mpe_mean), f2(f.maxpe_mean), f2(f.worst)]
        if extra:
            cells += extra(p)
        out.append("| " + " | ".join(cells) + " |")
    return out


def table2(rows):
    head = ["| policy | static MPE | static MaxPE | static WC | flutter MPE | flutter MaxPE | flutter WC |",
            "|---|" + "---:|" * 6]
    return "\n".join(head + rudder_rows(rows, ["film", "film_hc", "lora16", "lora16_hc"]))


def read_csv(name):
    path = os.path.join(DATA, name)
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def lipschitz():
    return {r["policy"]: r for r in read_csv("lipschitz.csv")}


def table3(rows):
    lip = lipschitz()
    head = ["| policy | static MPE | static MaxPE | static WC | flutter MPE | flutter MaxPE | flutter WC | "
            "Lipschitz (λ = 0) | Lipschitz (worst λ) |", "|---|" + "---:|" * 8]
    extra = lambda p: [f2(float(lip[p]["lipschitz_nominal"])), f2(float(lip[p]["lipschitz_worst"]))]
    return "\n".join(head + rudder_rows(rows, ["lora8", "lora16", "lora32", "lora48", "lora64"], extra))


def table_lipschitz():
    lip = lipschitz()
    out = ["| policy | Lipschitz bound (λ = 0) | Lipschitz bound (worst training λ) |", "|---|---:|---:|"]
    for p in POLICIES:
        out.append(f"| {p} | {float(lip[p]['lipschitz_nominal']):.2f} | {float(lip[p]['lipschitz_worst']):.2f} |")
    return "\n".join(out)


def table4():
    rows = {r["policy"]: r for r in read_csv("table4.csv")}
    out = ["| policy | parameters (ours) | parameters (SB3-equivalent) | actor FLOPs | s per iteration "
           "(median) | rollout | inference | GAE | update |", "|---|" + "---:|" * 8]
    for p in POLICIES:
        r = rows[p]
        out.append("| " + " | ".join([p, f"{int(r['params']):,}", f"{int(r['params_sb3']):,}",
                                      f"{int(r['flops']):,}", f"{float(r['s_per_iter']):.3f}",
                                      f"{float(r['rollout_pct']):.0f} %", f"{float(r['inference_pct']):.0f} %",
                                      f"{float(r['gae_pct']):.0f} %", f"{float(r['update_pct']):.0f} %"]) + " |")
    return "\n".join(out)


def fig2_csv(rows):
    """The data of Fig. 2: mean MaxPE per policy (the nine), protocol, actuator and λ̄."""
    acc = {}
    for r in rows:
        if r["protocol"] == "nominal" or r["policy"] not in POLICIES or not math.isfinite(r["maxpe"]):
            continue
        k = (r["policy"], r["protocol"], r["actuator"], float(r["lam_bar"]))
        s = acc.setdefault(k, [0, 0.0])
        s[0] += 1
        s[1] += r["maxpe"]
    out = io.StringIO()
    out.write("policy,protocol,actuator,lam_bar,episodes,maxpe_mean\n")
    for k in sorted(acc, key=lambda k: (POLICIES.index(k[0]), k[1], ACTUATORS.index(k[2]), k[3])):
        n, s = acc[k]
        out.write(f"{k[0]},{k[1]},{k[2]},{k[3]:g},{n},{s / n:.6g}\n")
    return out.getvalue()


SURFACES = ("e", "a", "r")


def table_smoothness(rows, policies):
    """Command roughness per protocol (docs/model.md §8): the episode means of the RMS command rate
    (°/s) and of the share of the command's variance above 2 Hz (%), elevator / aileron / rudder."""
    out = ["| policy | static rate E/A/R °/s | static above 2 Hz E/A/R % | flutter rate E/A/R °/s | "
           "flutter above 2 Hz E/A/R % | nominal rate E/A/R °/s | nominal above 2 Hz E/A/R % |",
           "|---|" + "---:|" * 6]
    for p in policies:
        cells = [p]
        for proto in ("static", "flutter", "nominal"):
            rs = [r for r in rows if r["policy"] == p and r["protocol"] == proto]

            def mean(key, k):
                v = [float(r[key]) for r in rs if math.isfinite(float(r[key]))]
                return k * sum(v) / len(v) if v else float("nan")
            cells.append(" / ".join(f"{mean('rate_rms_' + j, 180 / math.pi):.1f}" for j in SURFACES))
            cells.append(" / ".join(f"{mean('hf_share_' + j, 100):.0f}" for j in SURFACES))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def table_severity_map():
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import severity_map
    specs = [f"{k}=" + os.path.join(DATA, f"severity_level{k}_episodes.csv.gz") for k in (0, 1, 2, 3)]
    specs += [f"{k}=" + os.path.join(DATA, f"severity_level{k}_fast_flutter_episodes.csv.gz") +
              ":fast_flutter" for k in (0, 1, 2, 3)]
    variants = ["mlp", "film_hc", "lora64"]
    rows = severity_map.compute(specs, variants, seeds=(1, 2, 3, 4, 5),
                                protocols=severity_map.PROTOCOLS)
    return severity_map.markdown(rows, variants).rstrip("\n")


def generated(rows):
    return {
        "severity_map": table_severity_map(),
        "smoothness": table_smoothness(rows, CONTROLLERS),
        "summary": table_summary(rows, CONTROLLERS),
        "table1": table1(rows, CONTROLLERS),
        "table2": table2(rows),
        "table3": table3(rows),
        "table4": table4(),
        "lipschitz": table_lipschitz(),
    }


BLOCK = re.compile(r"(<!-- generated: (\w+) -->\n)(.*?)(<!-- end: \2 -->)", re.DOTALL)


def fill(text, tables, name):
    missing = []

    def sub(m):
        key = m.group(2)
        if key not in tables:
            missing.append(key)
            return m.group(0)
        return m.group(1) + tables[key] + "\n" + m.group(4)

    out = BLOCK.sub(sub, text)
    if missing:
        raise SystemExit(f"results_tables: {name}: unknown generated block(s) {', '.join(missing)}")
    return out


def cross_check(rows):
    """The C++ evaluation's own Table I against this re-derivation (two implementations)."""
    bad = []
    for r in read_csv("table1.csv"):
        x = group(rows, r["policy"], r["protocol"], None if r["actuator"] == "none" else r["actuator"])
        for ours, theirs, what in ((x.n, int(r["episodes"]), "episodes"),
                                   (x.mpe_mean, float(r["mpe_mean"]), "mpe_mean"),
                                   (x.maxpe_mean, float(r["maxpe_mean"]), "maxpe_mean"),
                                   (x.worst, float(r["maxpe_worst"]), "maxpe_worst"),
                                   (x.sd, float(r["maxpe_sd"]), "maxpe_sd"),
                                   (x.departed, int(r["departures"]), "departures"),
                                   (x.ground, int(r["ground"]), "ground")):
            if not math.isclose(ours, theirs, rel_tol=1e-9, abs_tol=1e-9):
                bad.append(f"table1.csv {r['policy']} {r['protocol']} {r['actuator']} {what}: "
                           f"{theirs} in the file, {ours} from the episodes")
    return bad


def main(argv):
    if len(argv) != 1 or argv[0] not in ("write", "check"):
        print(__doc__, file=sys.stderr)
        return 2
    rows = read_episodes(os.path.join(DATA, "episodes.csv.gz"))
    tables = generated(rows)
    files = {os.path.join("docs", "RESULTS.md"): None}
    problems = cross_check(rows)
    outputs = {}
    for rel in files:
        path = os.path.join(ROOT, rel)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        outputs[rel] = (text, fill(text, tables, rel))
    fig2 = os.path.join("docs", "results", "data", "fig2_maxpe_by_deflection.csv")
    outputs[fig2] = (open(os.path.join(ROOT, fig2)).read() if os.path.exists(os.path.join(ROOT, fig2)) else "",
                     fig2_csv(rows))
    for rel, (old, new) in outputs.items():
        if old == new:
            continue
        if argv[0] == "write":
            tmp = os.path.join(ROOT, rel) + ".tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                f.write(new)
            os.replace(tmp, os.path.join(ROOT, rel))
            print(f"results_tables: wrote {rel}")
        else:
            problems.append(f"{rel}: differs from what docs/results/data/ gives "
                            "(tools/results_tables.py write)")
    for p in problems:
        print(p)
    if problems:
        return 1
    if argv[0] == "check":
        print(f"results_tables: {len(tables)} tables and Fig. 2's data agree with {len(rows)} episodes; "
              "table1.csv agrees with the re-derivation")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
