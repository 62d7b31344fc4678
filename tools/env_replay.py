#!/usr/bin/python3
"""Golden replay of the flight environment, written from docs/model.md (§2, §4, §6, §7, §8).

Reads a trajectory that test/env/replay_test.cpp recorded from FlightVecEnv (meta.csv, prims.csv,
paths.csv, steps.csv in each directory given) and recomputes, step by step and row by row, from the
recorded true states, actions, paths, primitive trims and disturbances:
  - the command, its control margin and the barrier and rate terms (§6, §7);
  - the virtual vehicle: e_along, τ, the segment holding τ, p_ref, χ_ref, ψ_ref, the trim
    references and the path error (§4);
  - the wind of each step (steady + R_Ib gust, attitude at the start of the step), the airspeed
    and the course (§3, §6);
  - stuck actuators and the Δ_C bounds (§2, §3);
  - the observation (34 entries, §6), the dense or sparse reward (§7) and the termination flags
    (§8).
The specific force is taken from the record (the simulator's output; the aerodynamic model has its
own goldens in test/sim). Measurement noise must be off: the record does not hold its draws.

Tolerances: every double quantity agrees to 1e-9 (absolute); an observation entry (float32 in the
env) must equal the script's double value rounded to float32, up to 1e-9 beyond half a float32
ulp. Exits 1 on any mismatch. Usage: tools/env_replay.py DIR [DIR ...]
"""
import csv
import math
import sys

import numpy as np

TOL = 1e-9


def load_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def vec(rec, name, n):
    return np.array([float(rec[f"{name}{j}"]) for j in range(n)])


def vec32(rec, name, n):
    """float32 columns (written with 9 significant digits: parse back to the exact float32)."""
    return np.array([rec[f"{name}{j}"] for j in range(n)], dtype=np.float32).astype(float)


def flat(v):
    """A scalar or an array as a list of floats."""
    return np.asarray(v, dtype=float).ravel().tolist()


def rot_ib(phi, theta, psi):
    """Body-to-NED rotation for ZYX Euler angles (model.md §1)."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    return np.array([[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
                     [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
                     [-st, sf * ct, cf * ct]])


def wrap(a):
    """Angle wrapped to [-π, π] (model.md §6)."""
    return a - 2.0 * math.pi * round(a / (2.0 * math.pi))


def clip(x, lo, hi):
    return min(max(x, lo), hi)


def margin(u, ref, lo, hi):
    """Control margin of one channel (model.md §6): 1 at the reference, 0 at a limit."""
    return min(max(0.0, (hi - u) / (hi - ref)), max(0.0, (u - lo) / (ref - lo)))


def point_on(seg, V, tau):
    """Reference position, course and unit tangent of a helix segment at path time τ (§4)."""
    s = tau - seg["t0"]
    kappa, gamma = seg["kappa"], seg["gamma"]
    Vh = V * math.cos(gamma)
    chi = seg["chi0"] + kappa * Vh * s
    if kappa != 0.0:
        x = seg["x0"] + (math.sin(chi) - math.sin(seg["chi0"])) / kappa
        y = seg["y0"] - (math.cos(chi) - math.cos(seg["chi0"])) / kappa
    else:
        x = seg["x0"] + Vh * s * math.cos(seg["chi0"])
        y = seg["y0"] + Vh * s * math.sin(seg["chi0"])
    z = seg["z0"] - V * math.sin(gamma) * s
    tangent = np.array([math.cos(gamma) * math.cos(chi), math.cos(gamma) * math.sin(chi),
                        -math.sin(gamma)])
    return np.array([x, y, z]), chi, tangent


def segment_at(path, tau):
    """Index of the segment with t0 ≤ τ < t0 + duration (the last one is open-ended)."""
    for i, seg in enumerate(path):
        if tau < seg["t0"] + seg["duration"] or i == len(path) - 1:
            return i
    raise AssertionError("empty path")


class Replay:
    def __init__(self, d):
        self.dir = d
        self.m = {r["key"]: float(r["value"]) for r in load_csv(f"{d}/meta.csv")}
        m = self.m
        if m["noise"] != 0.0:
            raise SystemExit(f"{d}: measurement noise was on; the record cannot be replayed")
        self.prims = {int(r["prim"]): {k: float(v) for k, v in r.items()}
                      for r in load_csv(f"{d}/prims.csv")}
        self.paths = {}
        for r in load_csv(f"{d}/paths.csv"):
            key = (int(r["row"]), int(r["episode"]))
            seg = {k: float(r[k]) for k in ("t0", "duration", "x0", "y0", "z0", "chi0", "kappa",
                                            "gamma")}
            seg["prim"] = int(r["prim"])
            self.paths.setdefault(key, []).append(seg)
        self.steps = load_csv(f"{d}/steps.csv")
        # limits and action scales (§2): surfaces ±max, propeller speed in the thrust fit's valid
        # band [max(n_min, n_valid_min), n_max], the throttle's scale half that band
        sat = [m["dE_max"], m["dA_max"], m["dR_max"]]
        n_lo = max(m["n_min"], m["n_valid_min"])
        self.lo = np.array([-sat[0], -sat[1], -sat[2], n_lo])
        # §2: the elevator stop at the deflection whose static pitching moment trims
        # f · α_stall, C_m0 + C_mα α + C_mδE δE = 0
        f_stop = m.get("elevator_stop_alpha", 0.0)
        if f_stop > 0.0:
            stop = -(m["Cm_0"] + m["Cm_alpha"] * f_stop * m["alpha_stall"]) / m["Cm_dE"]
            self.lo[0] = max(self.lo[0], stop)
        self.hi = np.array([sat[0], sat[1], sat[2], m["n_max"]])
        self.s = np.array([sat[0], sat[1], sat[2], 0.5 * (m["n_max"] - n_lo)])
        # §7: the rate penalty in action units (Δδ / s) or raw (rad, rev/s)
        self.rate_units = np.ones(4) if m["rate_raw"] else self.s
        self.rate_weights = np.array([m[f"rate_weight_{j}"] for j in range(4)])
        self.cmd_scale = np.array([sat[0], sat[1], sat[2], m["n_max"]])
        self.act_max = [m["dE_max"], m["dA_max"], m["dA_max"], m["dR_max"], m["n_max"]]
        self.errors = {}  # quantity -> max error
        self.failures = []
        self.checked = {"step": 0, "final": 0, "reset": 0}
        # §3: the airspeed the policy and the airspeed law see, low-passed when τ_V > 0; its state
        # per row (the filter starts an episode on the true airspeed)
        tau_v = m.get("airspeed_filter_s", 0.0)
        self.va_gain = m["dt"] / (tau_v + m["dt"]) if tau_v > 0.0 else None
        self.va_seen = {}
        self.obs_exact = 0
        self.obs_total = 0
        # what the record exercised (a replay of trim flight alone would test little)
        self.cover = {"stuck steps": 0, "lambda changes": 0, "saturated commands": 0,
                      "clipped actions": 0, "segment changes": 0, "clipped observations": 0,
                      "stall-margin steps": 0}
        if m["stall_margin_alpha"] > 0.0:
            self.cover["alpha-margin steps"] = 0
        if m.get("stall_margin_load", 0.0) > 0.0:
            self.cover["lift-demand-margin steps"] = 0

    # ---- bookkeeping ----------------------------------------------------------------------------
    def check(self, what, got, want, rec, tol=TOL):
        got, want = flat(got), flat(want)
        err = max((abs(g - w) if g != w else 0.0) for g, w in zip(got, want))
        if math.isnan(err):
            err = math.inf
        if err > self.errors.get(what, 0.0):
            self.errors[what] = err
        if not err <= tol:
            self.failures.append(f"{rec['kind']} row {rec['row']} k {rec['k']} ep_step "
                                 f"{rec['ep_step']}: {what} env {got} replay {want} (|Δ| {err:.3g})")

    def check_obs(self, obs_env, obs_rep, rec):
        """float32 entries against the double replay: rounding to float32 is the only allowance."""
        want = np.array(obs_rep)
        excess = np.abs(obs_env - want) - 0.5 * np.spacing(np.abs(want).astype(np.float32))
        self.obs_total += want.size
        self.obs_exact += int(np.sum(want.astype(np.float32).astype(float) == obs_env))
        worst = float(np.max(excess))
        key = "obs (beyond float32 rounding)"
        self.errors[key] = max(self.errors.get(key, -math.inf), worst)
        if not worst <= TOL:
            for j in np.flatnonzero(~(excess <= TOL)):
                self.failures.append(f"{rec['kind']} row {rec['row']} k {rec['k']}: obs[{j}] env "
                                     f"{obs_env[j]!r} replay {want[j]!r}")

    # ---- the equations ------------------------------------------------------------------------
    def reference(self, rec, tau):
        """§4: segment, reference point and the trim references at τ."""
        path = self.paths[(int(rec["row"]), int(float(rec["episode"])))]
        i = segment_at(path, tau)
        seg = path[i]
        p_ref, chi_ref, tangent = point_on(seg, self.m["airspeed_nom"], tau)
        trim = dict(self.prims[seg["prim"]])
        # roll-in: during the first roll_in s of path time of a segment after the first, the trim
        # references are the previous segment's moved a fraction (τ − t0) / roll_in towards these
        roll_in = self.m.get("roll_in", 0.0)
        if roll_in > 0 and i > 0 and tau - seg["t0"] < roll_in:
            w = (tau - seg["t0"]) / roll_in
            prev = self.prims[path[i - 1]["prim"]]
            trim = {k: prev[k] + w * (trim[k] - prev[k]) for k in trim}
        return {"seg": i, "kappa": seg["kappa"], "gamma": seg["gamma"], "p_ref": p_ref,
                "chi_ref": chi_ref, "tangent": tangent,
                "psi_ref": chi_ref - trim["chi_minus_psi"], "phi_ref": trim["phi"],
                "theta_ref": trim["theta"],
                "omega_ref": np.array([trim["p"], trim["q"], trim["r"]]),
                "cmd_ref": np.array([trim[f"cmd{j}"] for j in range(4)]),
                "f_ref": np.array([trim[f"f{j}"] for j in range(3)])}

    @staticmethod
    def wind_of(rec):
        """§3: NED wind held over a step: steady + R_Ib(Θ at the step's start) · body gust."""
        x = vec(rec, "x", 17)
        return vec(rec, "wind", 3) + rot_ib(x[6], x[7], x[8]) @ vec(rec, "gust", 3)

    def outputs(self, x, wind):
        """Airspeed, course and angle of attack of state x under a NED wind (§1, §6)."""
        R = rot_ib(x[6], x[7], x[8])
        v_r = x[3:6] - R.T @ wind
        v_ned = R @ x[3:6]
        self.alpha = math.atan2(v_r[2], v_r[0])
        return float(np.linalg.norm(v_r)), math.atan2(v_ned[1], v_ned[0]), v_ned, R

    def tracking_errors(self, x, R, chi, ref):
        e_pos = R.T @ (x[0:3] - ref["p_ref"])
        return np.array([x[9] - ref["omega_ref"][0], x[10] - ref["omega_ref"][1],
                         x[11] - ref["omega_ref"][2], wrap(x[6] - ref["phi_ref"]),
                         x[7] - ref["theta_ref"], wrap(chi - ref["chi_ref"]),
                         e_pos[0], e_pos[1], e_pos[2]])

    def reward(self, errors, barrier, rate, Va, alpha, phi):
        m = self.m
        # §7: the stall-margin barrier on the true airspeed and angle of attack: 1 at V_nom and
        # above and at α up to stall_margin_alpha, 0 at V_stall or at the stall angle
        m_v = clip((Va - m["V_stall"]) / (m["airspeed_nom"] - m["V_stall"]), 0.0, 1.0)
        m_a = clip((m["alpha_stall"] - alpha) / (m["alpha_stall"] - m["stall_margin_alpha"]),
                   0.0, 1.0) if m["stall_margin_alpha"] > 0.0 else 1.0
        # the lift-demand margin: a level turn at bank φ and airspeed V_r needs the share
        # (V_stall / V_r)² / cos φ of C_Lmax; 1 up to stall_margin_load, 0 at the whole of it
        # (and beyond 90° of bank, where no level turn exists)
        c_m = m.get("stall_margin_load", 0.0)
        if c_m > 0.0:
            cphi = math.cos(phi)
            share = (m["V_stall"] / Va) ** 2 / cphi if cphi > 1e-3 else math.inf
            m_n = clip(1.0 - (share - c_m) / (1.0 - c_m), 0.0, 1.0)
        else:
            m_n = 1.0
        if m_v < 1.0:
            self.cover["stall-margin steps"] += 1
        if m_a < m_v:
            self.cover["alpha-margin steps"] += 1
        if m_n < min(m_v, m_a):
            self.cover["lift-demand-margin steps"] += 1
        stall = m["stall_margin_weight"] * math.log(min(m_v, m_a, m_n) + m["margin_eps"])
        if m["sparse"]:
            track = 0.0
            for j, e in enumerate(errors):
                a = abs(e)
                track += 1.0 if a <= m[f"tight_{j}"] else (
                    m["loose_value"] if a <= m[f"loose_{j}"] else 0.0)
            inputs = m["sparse_input_terms"] != 0.0
        else:
            track = sum(m[f"k1_{j}"] * math.exp(-m[f"k2_{j}"] * abs(e))
                        for j, e in enumerate(errors))
            inputs = True
        return track + ((m["k3"] * barrier - m["k4"] * rate) if inputs else 0.0) + stall

    def observation(self, x, Va, chi, R, f, ref, cmd, mar):
        m = self.m
        e = x[0:3] - ref["p_ref"]
        eb = R.T @ e
        raw = [(x[9] - ref["omega_ref"][0]) / m["scale_omega"],
               (x[10] - ref["omega_ref"][1]) / m["scale_omega"],
               (x[11] - ref["omega_ref"][2]) / m["scale_omega"],
               (Va - m["airspeed_nom"]) / m["scale_airspeed"],
               wrap(x[6] - ref["phi_ref"]) / m["scale_phi"],
               (x[7] - ref["theta_ref"]) / m["scale_theta"],
               wrap(x[8] - ref["psi_ref"]) / m["scale_psi"]]
        raw += list(eb / m["scale_pos_body"])
        raw += list((f - ref["f_ref"]) / m["scale_f"])
        raw += list(ref["cmd_ref"] / self.cmd_scale)
        raw += list(cmd / self.cmd_scale)
        raw += list(mar)
        raw += [ref["kappa"] / m["scale_kappa"], ref["gamma"] / m["scale_gamma"]]
        raw += list(e / m["scale_pos_ned"])
        raw += [math.sin(chi), math.cos(chi), math.sin(chi - ref["chi_ref"]),
                math.cos(chi - ref["chi_ref"])]
        return [clip(v, -1.0, 1.0) for v in raw]

    # ---- one record ---------------------------------------------------------------------------
    def replay(self, rec, prev):
        m = self.m
        x = vec(rec, "x", 17)
        kind = rec["kind"]
        if kind == "reset":
            tau = 0.0
            ref = self.reference(rec, tau)
            cmd = ref["cmd_ref"]  # an episode starts at the first segment's trim command
            mar = np.array([margin(cmd[j], ref["cmd_ref"][j], self.lo[j], self.hi[j])
                            for j in range(4)])
            wind = self.wind_of(rec)
        else:
            # §6/§7: command from the action and the reference the action was applied to (τ_k)
            x_prev = vec(prev, "x", 17)
            tau_prev = float(prev["tau"])
            ref_prev = self.reference(prev, tau_prev)
            a = np.clip(vec32(rec, "a", 4), -1.0, 1.0)
            cmd = np.clip(ref_prev["cmd_ref"] + a * self.s, self.lo, self.hi)
            mar = np.array([margin(cmd[j], ref_prev["cmd_ref"][j], self.lo[j], self.hi[j])
                            for j in range(4)])
            barrier = sum(math.log(mj + m["margin_eps"]) for mj in mar)
            self.cover["saturated commands"] += int(np.any(mar == 0.0))
            self.cover["clipped actions"] += int(np.any(np.abs(vec32(rec, "a", 4)) > 1.0))
            rate = float(np.sum(self.rate_weights
                                * ((cmd - vec(prev, "cmd", 4)) / self.rate_units) ** 2))
            # §4: the virtual vehicle advances with a weighted sum of the aircraft's progress along
            # the tangent of step k (its inertial velocity after the step, from the state), the
            # nominal clock and the airspeed of the last observation (noise is off: the true one
            # of step k, low-passed when the filter is on), plus the along-track error at step k
            e_along = float(ref_prev["tangent"] @ (x_prev[0:3] - ref_prev["p_ref"]))
            self.check("e_along (previous step)", float(prev["e_along"]), e_along, rec)
            v_ned_now = rot_ib(x[6], x[7], x[8]) @ x[3:6]
            V = m["airspeed_nom"]
            progress = float(ref_prev["tangent"] @ v_ned_now) / V
            tau_rate = (m["w_progress"] * progress + m["w_clock"]
                        + m["w_air"] * (self.va_seen[rec["row"]] / V) + m["k_s"] * e_along / V)
            tau = tau_prev + m["dt"] * clip(tau_rate, m["rate_min"], m["rate_max"])
            ref = self.reference(rec, tau)
            wind = self.wind_of(prev)
            # §2: a stuck actuator holds λ_val · δ_max exactly over the step
            lam = vec(prev, "lam", 6)
            self.cover["stuck steps"] += int(np.any(lam[0::2] != 0.0))
            self.cover["lambda changes"] += int(np.any(vec(rec, "lam", 6) != lam))
            self.cover["segment changes"] += int(ref["seg"] != ref_prev["seg"])
            for f, act in enumerate((2, 1, 3)):  # right aileron, left aileron, rudder
                if lam[2 * f] != 0.0:
                    self.check("stuck actuator", x[12 + act], lam[2 * f + 1] * self.act_max[act],
                               rec, tol=0.0)
            # §3: Δ_C stays in its bounds and moves at most rate · Δt per step
            dc, dc_prev = vec(rec, "dC", 6), vec(prev, "dC", 6)
            for j in range(6):
                if abs(dc[j]) > m[f"dc_max_{j}"] * (1 + 1e-12) or \
                        abs(dc[j] - dc_prev[j]) > m[f"dc_rate_{j}"] * m["dt"] * (1 + 1e-9):
                    self.failures.append(f"row {rec['row']} k {rec['k']}: Δ_C[{j}] {dc[j]} "
                                         f"(previous {dc_prev[j]}) outside its bounds")
        self.check("tau", float(rec["tau"]), tau, rec)
        self.check("segment", float(rec["segment"]), ref["seg"], rec, tol=0.0)
        self.check("kappa, gamma", [float(rec["kappa"]), float(rec["gamma"])],
                   [ref["kappa"], ref["gamma"]], rec)
        self.check("p_ref", vec(rec, "p_ref", 3), ref["p_ref"], rec)
        self.check("chi_ref", float(rec["chi_ref"]), ref["chi_ref"], rec)
        self.check("psi_ref, phi_ref, theta_ref",
                   [float(rec[k]) for k in ("psi_ref", "phi_ref", "theta_ref")],
                   [ref["psi_ref"], ref["phi_ref"], ref["theta_ref"]], rec)
        self.check("omega_ref", vec(rec, "omega_ref", 3), ref["omega_ref"], rec)
        self.check("cmd_ref", vec(rec, "cmd_ref", 4), ref["cmd_ref"], rec)
        self.check("cmd", vec(rec, "cmd", 4), cmd, rec)
        Va, chi, v_ned, R = self.outputs(x, wind)
        self.check("airspeed", float(rec["airspeed"]), Va, rec)
        self.check("v_ned", vec(rec, "v_ned", 3), v_ned, rec)
        path_error = float(np.linalg.norm(x[0:3] - ref["p_ref"]))
        self.check("path_error", float(rec["path_error"]), path_error, rec)
        f = vec(rec, "f", 3)
        row = rec["row"]
        if kind == "reset" or self.va_gain is None:
            self.va_seen[row] = Va
        else:
            self.va_seen[row] += self.va_gain * (Va - self.va_seen[row])
        obs = self.observation(x, self.va_seen[row], chi, R, f, ref, cmd, mar)
        self.cover["clipped observations"] += sum(abs(v) == 1.0 for v in obs[:30])
        self.check_obs(vec32(rec, "obs", 34), obs, rec)
        if kind != "reset":
            r = self.reward(self.tracking_errors(x, R, chi, ref), barrier, rate, Va, self.alpha,
                            x[6])
            self.check("reward", float(rec["reward"]), r, rec)
            self.check("reward output (float32)", float(np.float32(rec["out_reward"])), float(np.float32(r)),
                       rec, tol=0.5 * float(np.spacing(np.float32(abs(r)))) + TOL)
            # §8: no row diverged here; airspeed limits, absurd rates or path error (bounds),
            # ground contact, then (training) path error, then time
            ground = m["ground"] != 0.0 and x[2] >= 0.0
            bounds = max(abs(x[9]), abs(x[10]), abs(x[11])) > m["rate_max"] or path_error > m["path_error_max"]
            ended = (Va < m["airspeed_min"] or Va > m["airspeed_max"] or bounds or ground
                     or path_error > m["path_limit"])
            timeout = not ended and int(float(rec["ep_step"])) >= int(m["episode_steps"])
            self.check("terminated, truncated",
                       [float(rec["terminated"]), float(rec["truncated"])],
                       [float(ended), float(timeout)], rec, tol=0.0)
            if (kind == "final") != (ended or timeout):
                self.failures.append(f"row {rec['row']} k {rec['k']}: kind {kind} but the "
                                     f"episode {'ended' if ended or timeout else 'runs'}")
        self.checked[kind] += 1

    def run(self):
        last = {}
        for rec in self.steps:
            row = rec["row"]
            self.replay(rec, last.get(row))
            last[row] = rec
        return self


def main(dirs):
    ok = True
    for d in dirs:
        r = Replay(d).run()
        n = sum(r.checked.values())
        mode = "sparse" if r.m["sparse"] else "dense"
        print(f"{d}: {mode} reward, {n} records ({r.checked['step']} steps, {r.checked['final']} "
              f"episode ends, {r.checked['reset']} resets); observation entries equal to the "
              f"float32-rounded replay: {r.obs_exact}/{r.obs_total}")
        for k, v in sorted(r.errors.items()):
            print(f"  max |env - replay| {k}: {v:.3g}")
        print("  exercised: " + ", ".join(f"{k} {v}" for k, v in r.cover.items()))
        if r.checked["step"] < 100 or r.checked["final"] < 1 or r.checked["reset"] < 2:
            r.failures.append("the record is too short to test anything")
        for k, v in r.cover.items():
            if v == 0:
                r.failures.append(f"the record never exercises {k}")
        for f in r.failures[:20]:
            print("  MISMATCH", f)
        if r.failures:
            print(f"  {len(r.failures)} mismatches")
            ok = False
    print("golden replay:", "pass" if ok else "FAIL", f"(tolerance {TOL:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1:]))
