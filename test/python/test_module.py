"""Tests of the Python module `hyperrl` (docs/python.md), run by CTest with Debian's /usr/bin/python3.

usage: test_module.py BUILD_PYTHON_DIR HYPERRL_BINARY SOURCE_DIR
The reference values come from outside the module where one exists: the MIL-F-8785C closed form
for the Dryden intensities, the `hyperrl` binary's own output for the trim and the episode sets.
"""
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

BUILD, BINARY, SOURCE = sys.argv[1:4]
sys.path.insert(0, BUILD)
import hyperrl  # noqa: E402


def random_actions(rng, n):
    return rng.uniform(-1.0, 1.0, size=(n, 4)).astype(np.float32)


def fly(env, steps, seed):
    """Steps with seeded random actions; returns the stacked (copied) observations and rewards."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset()
    out_obs, out_rew = [obs.copy()], []
    for _ in range(steps):
        obs, rew, _, _, _ = env.step(random_actions(rng, env.num_envs))
        out_obs.append(obs.copy())
        out_rew.append(rew.copy())
    return np.stack(out_obs), np.stack(out_rew)


class Import(unittest.TestCase):
    def test_no_libtorch(self):
        # the module links only the plain-C++ libraries: importing it must not map LibTorch
        code = ("import sys; sys.path.insert(0, %r); import hyperrl; "
                "maps = open('/proc/self/maps').read(); "
                "print('torch' in sys.modules, 'libtorch' in maps)" % BUILD)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout.split()
        self.assertEqual(out, ["False", "False"])


class Shapes(unittest.TestCase):
    def test_reset_and_step(self):
        env = hyperrl.FlightVecEnv(5, seed=2)
        self.assertEqual(env.observation_shape, (34,))
        self.assertEqual(env.action_shape, (4,))
        self.assertEqual(env.lam_shape, (6,))
        self.assertEqual(len(env.observation_names), 34)
        self.assertEqual(env.action_names, ["dE", "dA", "dR", "n"])
        self.assertEqual(env.lam_names, ["fail_Ar", "val_Ar", "fail_Al", "val_Al", "fail_R", "val_R"])
        obs, info = env.reset()
        self.assertEqual((obs.shape, obs.dtype), ((5, 34), np.float32))
        self.assertEqual((info["lam"].shape, info["lam"].dtype), ((5, 6), np.float32))
        obs, rew, term, trunc, info = env.step(np.zeros((5, 4), np.float32))
        self.assertEqual((rew.shape, rew.dtype), ((5,), np.float32))
        self.assertEqual((term.shape, term.dtype), ((5,), np.bool_))
        self.assertEqual((trunc.shape, trunc.dtype), ((5,), np.bool_))
        self.assertEqual(info["final_obs"].shape, (5, 34))
        self.assertEqual(info["_final_obs"].dtype, np.bool_)
        self.assertTrue(np.all(np.isfinite(obs)) and np.all(np.abs(obs) <= 1.0))
        self.assertEqual(env.episode_steps, 1500)

    def test_gymnasium_spaces(self):
        env = hyperrl.FlightVecEnv(1)
        try:
            import gymnasium  # noqa: F401
        except ImportError:
            with self.assertRaises(AttributeError):
                env.single_observation_space
            return
        self.assertEqual(env.single_observation_space.shape, (34,))
        self.assertEqual(env.single_action_space.shape, (4,))


class ZeroCopy(unittest.TestCase):
    def test_buffers_are_stable_views(self):
        env = hyperrl.FlightVecEnv(16, seed=4)
        obs0, info0 = env.reset()
        addr = obs0.__array_interface__["data"][0]
        rng = np.random.default_rng(0)
        for _ in range(20):
            obs, rew, term, trunc, info = env.step(random_actions(rng, 16))
            self.assertEqual(obs.__array_interface__["data"][0], addr)
            self.assertEqual(info["lam"].__array_interface__["data"][0],
                             info0["lam"].__array_interface__["data"][0])
            self.assertFalse(obs.flags["OWNDATA"])
        # the first view sees what the env wrote last: it is the env's buffer, not a copy
        np.testing.assert_array_equal(obs0, obs)

    def test_float64_and_strided_actions_are_converted(self):
        a = hyperrl.FlightVecEnv(8, seed=5)
        b = hyperrl.FlightVecEnv(8, seed=5)
        a.reset()
        b.reset()
        rng = np.random.default_rng(1)
        for _ in range(10):
            act = random_actions(rng, 8)
            oa, ra, *_ = a.step(act)
            wide = np.zeros((8, 8), np.float64)
            wide[:, ::2] = act  # float64, non-contiguous
            ob, rb, *_ = b.step(wide[:, ::2])
            np.testing.assert_array_equal(oa, ob)
            np.testing.assert_array_equal(ra, rb)


class Determinism(unittest.TestCase):
    def test_thread_counts_agree(self):
        o1, r1 = fly(hyperrl.FlightVecEnv(64, seed=7, threads=1), 150, seed=3)
        o2, r2 = fly(hyperrl.FlightVecEnv(64, seed=7, threads=2), 150, seed=3)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)

    def test_seed_changes_the_episodes(self):
        o1, _ = fly(hyperrl.FlightVecEnv(4, seed=7), 5, seed=3)
        o2, _ = fly(hyperrl.FlightVecEnv(4, seed=8), 5, seed=3)
        self.assertFalse(np.array_equal(o1, o2))
        env = hyperrl.FlightVecEnv(4, seed=8)
        env.reset(seed=7)  # reset(seed) re-keys the set
        self.assertEqual(env.episodes.seed, 7)

    def test_state_round_trip(self):
        env = hyperrl.FlightVecEnv(8, seed=9)
        rng = np.random.default_rng(2)
        env.reset()
        for _ in range(30):
            env.step(random_actions(rng, 8))
        state = env.get_state()
        acts = [random_actions(rng, 8) for _ in range(20)]
        ref = [env.step(a)[0].copy() for a in acts]
        env.set_state(state)
        for a, o in zip(acts, ref):
            np.testing.assert_array_equal(env.step(a)[0], o)


class Seeding(unittest.TestCase):
    def test_reset_without_a_seed_continues(self):
        # reset() continues after every episode started (Gymnasium continues its stream); reset(k)
        # restarts the set keyed by k at its first episode
        env = hyperrl.FlightVecEnv(3, seed=4)
        first, _ = env.reset()
        first = first.copy()
        env.step(np.zeros((3, 4), np.float32))
        again, _ = env.reset()
        self.assertEqual(env.episodes.first, 3)  # episodes 0-2 were started
        self.assertFalse(np.array_equal(first, again))
        keyed, _ = env.reset(seed=4)
        np.testing.assert_array_equal(keyed, first)
        self.assertEqual(env.episodes.first, 0)
        bounded = hyperrl.FlightVecEnv(4, protocol="static", episodes=6)
        bounded.reset()
        bounded.reset()  # episodes 4 and 5 are left: two rows fly them, two are exhausted
        self.assertEqual(list(bounded.active), [True, True, False, False])

    def test_reset_mask_restarts_only_its_rows(self):
        env = hyperrl.FlightVecEnv(4, seed=5)
        env.reset()
        rng = np.random.default_rng(1)
        for _ in range(5):
            env.step(random_actions(rng, 4) * 0.1)
        before = env.step(np.zeros((4, 4), np.float32))[0].copy()
        obs, _ = env.reset(options={"reset_mask": np.array([False, True, False, False])})
        np.testing.assert_array_equal(obs[[0, 2, 3]], before[[0, 2, 3]])
        # row 1 starts its next episode, 1 + 4: the first observation a fresh env gives it
        ref = hyperrl.FlightVecEnv(1, seed=5, first=5)
        np.testing.assert_array_equal(obs[1], ref.reset()[0][0])
        for bad in ({"reset_mask": np.ones(3, bool)}, {"bogus": 1}):
            with self.assertRaises(ValueError):
                env.reset(options=bad)


class Threads(unittest.TestCase):
    def test_two_threads_on_one_env(self):
        # calls from two Python threads are serialised by the env (docs/python.md, "Threads"):
        # stepping from both, one also resetting and saving state, never crashes or hangs
        import threading
        for rep in range(20):
            env = hyperrl.FlightVecEnv(16, seed=rep, threads=1 + rep % 2)
            env.reset()
            errors, done = [], []

            def worker(k):
                try:
                    rng = np.random.default_rng(100 * rep + k)
                    for i in range(1500):
                        obs, rew, term, trunc, info = env.step(random_actions(rng, 16))
                        if k == 1 and i % 250 == 0:
                            env.reset()
                            env.set_state(env.get_state())
                    done.append(k)
                except Exception as e:  # noqa: BLE001 - any error fails the test below
                    errors.append(repr(e))

            ts = [threading.Thread(target=worker, args=(k,)) for k in (0, 1)]
            for t in ts:
                t.start()
            for t in ts:
                t.join(timeout=120)
            self.assertFalse(any(t.is_alive() for t in ts), f"repetition {rep}: a thread hangs")
            self.assertEqual(errors, [], f"repetition {rep}")
            self.assertEqual(sorted(done), [0, 1])
            obs, _, _, _, _ = env.step(np.zeros((16, 4), np.float32))
            self.assertTrue(np.isfinite(obs).all())


class Errors(unittest.TestCase):
    def test_bad_config_raises_with_file_line_key(self):
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
            f.write("env:\n  dt: 0.04\n  noise:\n    airspeed_mps: -2\n")
        try:
            with self.assertRaises(hyperrl.ConfigError) as cm:
                hyperrl.FlightVecEnv(2, config=f.name)
        finally:
            os.unlink(f.name)
        msg = str(cm.exception)
        self.assertIn(f.name, msg)
        self.assertIn("line 4", msg)
        self.assertIn("env.noise.airspeed_mps", msg)
        self.assertTrue(issubclass(hyperrl.ConfigError, ValueError))

    def test_unknown_override_key(self):
        with self.assertRaises(hyperrl.ConfigError) as cm:
            hyperrl.FlightVecEnv(2, overrides={"env.reward.stall_margin_wieght": 0.1})
        self.assertIn("env.reward.stall_margin_wieght", str(cm.exception))

    def test_override_keys_without_the_prefix(self):
        # "noise.enabled" is "env.noise.enabled"; an unknown key is an error either way, never ignored
        env = hyperrl.FlightVecEnv(2, overrides={"dt": 0.02})
        self.assertEqual(env.episode_steps, 3000)
        self.assertEqual(hyperrl.FlightVecEnv(2, overrides=["env.dt=0.02"]).episode_steps, 3000)
        for bad in ({"bogus.key": 1}, ["bogus.key=1"]):
            with self.assertRaises(hyperrl.ConfigError) as cm:
                hyperrl.FlightVecEnv(2, overrides=bad)
            self.assertIn("env.bogus", str(cm.exception))

    def test_bad_protocol_is_a_value_error(self):
        with self.assertRaises(ValueError) as cm:
            hyperrl.FlightVecEnv(2, protocol="bogus")
        self.assertIn("bogus", str(cm.exception))

    def test_overrides_take_effect(self):
        env = hyperrl.FlightVecEnv(2, overrides={"env.noise.enabled": False, "env.dt": 0.02})
        self.assertEqual(env.dt, 0.02)
        self.assertEqual(env.episode_steps, 3000)

    def test_bad_actions(self):
        env = hyperrl.FlightVecEnv(4)
        with self.assertRaises(hyperrl.Error):
            env.step(np.zeros((4, 4), np.float32))  # before reset()
        env.reset()
        for bad in (np.zeros((4, 3), np.float32), np.zeros((3, 4), np.float32),
                    np.zeros(16, np.float32), np.zeros((4, 4, 1), np.float32)):
            with self.assertRaises(ValueError):
                env.step(bad)
        with self.assertRaises(ValueError):
            env.step(np.array([["a"] * 4] * 4))

    def test_config_file_without_env_section(self):
        # a typo such as `evn:` ran on the defaults without a word
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
            f.write("evn:\n  dt: 0.02\n")
        try:
            with self.assertRaises(hyperrl.ConfigError) as cm:
                hyperrl.FlightVecEnv(2, config=f.name)
        finally:
            os.unlink(f.name)
        self.assertIn("no env: section", str(cm.exception))
        self.assertIn("evn", str(cm.exception))

    def test_damaged_state_is_refused(self):
        env = hyperrl.FlightVecEnv(3, seed=2)
        env.reset()
        env.step(np.zeros((3, 4), np.float32))
        state = bytearray(env.get_state())
        ref = env.step(np.zeros((3, 4), np.float32))[0].copy()
        for at in (40, len(state) // 2, len(state) - 9):
            bad = bytearray(state)
            bad[at] ^= 0x10
            with self.assertRaises(hyperrl.Error) as cm:
                env.set_state(bytes(bad))
            self.assertIn("damaged", str(cm.exception))
        env.set_state(bytes(state))  # the intact state still loads, and continues exactly
        np.testing.assert_array_equal(env.step(np.zeros((3, 4), np.float32))[0], ref)

    def test_exhausted_rows_are_zero(self):
        env = hyperrl.FlightVecEnv(3, protocol="nominal", episodes=1, overrides={"episode_s": 1.0})
        obs, info = env.reset()
        self.assertTrue(np.all(obs[1:] == 0) and np.all(info["lam"][1:] == 0))
        for _ in range(40):
            obs, rew, term, trunc, info = env.step(np.full((3, 4), 0.3, np.float32))
            self.assertTrue(np.all(obs[1:] == 0) and np.all(rew[1:] == 0))
            self.assertFalse(term[1:].any() or trunc[1:].any())
        self.assertTrue(env.all_done)
        self.assertTrue(np.all(obs == 0))

    def test_num_envs_is_bounded(self):
        with self.assertRaises(ValueError) as cm:
            hyperrl.FlightVecEnv(2 ** 20)
        self.assertIn("65536", str(cm.exception))
        self.assertIn("6.4 GB", str(cm.exception))

    def test_nonfinite_actions(self):
        # by default a non-finite action ends its row's episode (cause nonfinite) and is counted
        bad = np.zeros((2, 4), np.float32)
        bad[1, 2] = np.nan
        env = hyperrl.FlightVecEnv(2)
        env.reset()
        _, _, term, _, info = env.step(bad)
        self.assertEqual(list(term), [False, True])
        self.assertEqual([e["cause"] for e in info["episodes"]], ["nonfinite"])
        strict = hyperrl.FlightVecEnv(2, nonfinite_actions="raise")
        strict.reset()
        with self.assertRaises(ValueError) as cm:
            strict.step(bad)
        self.assertIn("[1, 2]", str(cm.exception))
        with self.assertRaises(ValueError):
            hyperrl.FlightVecEnv(2, nonfinite_actions="ignore")

    def test_bad_arguments(self):
        for kw in ({"num_envs": 0}, {"num_envs": 2, "threads": 0}, {"num_envs": 2, "seed": -1},
                   {"num_envs": 2, "protocol": "statc"}, {"num_envs": 2, "episodes": 10}):
            with self.assertRaises((ValueError, hyperrl.Error), msg=str(kw)):
                hyperrl.FlightVecEnv(**kw)
        with self.assertRaises(ValueError):
            hyperrl.trim(airspeed=21.0, gamma=3.0)


class EvaluationSets(unittest.TestCase):
    def test_bounded_set_runs_each_episode_once(self):
        env = hyperrl.FlightVecEnv(6, protocol="static", episodes=15,
                                   overrides={"env.episode_s": 2.0})
        self.assertEqual((env.episodes.protocol, env.episodes.seed, env.episodes.count),
                         ("static", 20240601, 15))
        env.reset()
        seen = []
        while not env.all_done:
            _, _, _, _, info = env.step(np.zeros((6, 4), np.float32))
            seen += info["episodes"]
        self.assertEqual(sorted(e["index"] for e in seen), list(range(15)))
        self.assertFalse(env.active.any())
        rows = hyperrl.summarise(seen, policy="zero", protocol="static")
        self.assertEqual(sum(r["episodes"] for r in rows), 15)
        self.assertTrue({r["actuator"] for r in rows} <= {"right_aileron", "left_aileron", "rudder"})
        csv = hyperrl.episodes_csv(seen, policy="zero", protocol="static").splitlines()
        self.assertEqual(len(csv), 16)
        self.assertTrue(csv[0].startswith("policy,protocol,episode,actuator,lam_bar,mpe,maxpe"))

    def test_eval_set_is_the_cli_set(self):
        # `hyperrl simulate` flies evaluation episode k open-loop on the trim command (action 0)
        # and prints its MPE/MaxPE; the module must fly the same episode to the same numbers.
        k = 3
        with tempfile.TemporaryDirectory() as d:
            out = subprocess.run([BINARY, "simulate", "--scenario", "flutter", "--episode", str(k),
                                  "--trace", os.path.join(d, "t.csv"), "--set", "env.episode_s=4"],
                                 capture_output=True, text=True, cwd=SOURCE)
        self.assertEqual(out.returncode, 0, out.stderr)
        env = hyperrl.FlightVecEnv(1, protocol="flutter", episodes=1, first=k,
                                   overrides={"env.episode_s": 4.0})
        env.reset()
        ep = []
        while not env.all_done:
            ep += env.step(np.zeros((1, 4), np.float32))[4]["episodes"]
        self.assertEqual(ep[0]["index"], k)
        self.assertIn("MPE %.2f m, MaxPE %.2f m, return %.2f" % (ep[0]["mpe"], ep[0]["maxpe"],
                                                                ep[0]["return"]), out.stdout)
        self.assertIn("%d steps, end %s" % (ep[0]["length"], ep[0]["cause"]), out.stdout)

    def test_autopilot_flies_as_the_cli(self):
        # the built-in autopilot from Python flies episode k as `hyperrl fly autopilot` does
        k = 2
        out = subprocess.run([BINARY, "fly", "autopilot_lambda", "--scenario", "static",
                              "--episode", str(k), "--set", "env.episode_s=6"],
                             capture_output=True, text=True, cwd=SOURCE)
        self.assertEqual(out.returncode, 0, out.stderr)
        env = hyperrl.FlightVecEnv(1, protocol="static", episodes=1, first=k,
                                   overrides={"env.episode_s": 6.0})
        ap = hyperrl.Autopilot(failure_aware=True, overrides={"env.episode_s": 6.0})
        obs, info = env.reset()
        ap.start(np.ones(1, bool))
        ep = []
        while not env.all_done:
            obs, _, term, trunc, info = env.step(ap.act(obs, info["lam"]))
            ap.start(term | trunc)
            ep += info["episodes"]
        self.assertIn("MPE %.3f m, MaxPE %.3f m" % (ep[0]["mpe"], ep[0]["maxpe"]), out.stdout)
        self.assertGreater(ap.gains["kp_phi"], 0.0)


class Physics(unittest.TestCase):
    def test_dryden_intensities_match_mil_f_8785c(self):
        # MIL-F-8785C low altitude: sigma_w = 0.1 W20, sigma_u = sigma_w / (0.177 + 0.000823 h)^0.4,
        # L_u = h / (0.177 + 0.000823 h)^1.2, h in feet; a day of samples estimates sigma_u to ~2 %.
        d = hyperrl.dryden(seconds=86400.0, seed=11)
        h = 100.0 / 0.3048
        kt = 1852.0 / 3600.0
        sw = 0.1 * 30.0 * kt
        su = sw / (0.177 + 0.000823 * h) ** 0.4
        lu = h / (0.177 + 0.000823 * h) ** 1.2 * 0.3048
        self.assertAlmostEqual(d["sigma_u"], su, places=9)
        self.assertAlmostEqual(d["sigma_w"], sw, places=9)
        self.assertAlmostEqual(d["L_u"], lu, places=6)
        g = d["gust"]
        self.assertEqual(g.shape, (int(86400.0 / 0.04) + 1, 3))
        self.assertLess(abs(g[:, 0].std() / su - 1.0), 0.06)
        self.assertLess(abs(g[:, 1].std() / su - 1.0), 0.06)
        self.assertLess(abs(g[:, 2].std() / sw - 1.0), 0.06)

    def test_dryden_is_the_cli_series(self):
        with tempfile.TemporaryDirectory() as dd:
            path = os.path.join(dd, "g.csv")
            subprocess.run([BINARY, "turbulence", "--seconds", "20", "--seed", "5", "--out", path],
                           check=True, capture_output=True)
            cli = np.loadtxt(path, delimiter=",", skiprows=1)
        d = hyperrl.dryden(seconds=20.0, seed=5)
        np.testing.assert_allclose(d["t"], cli[:, 0], atol=1e-4)
        np.testing.assert_allclose(d["gust"], cli[:, 1:], rtol=1e-8, atol=1e-12)

    def test_trim(self):
        t = hyperrl.trim(airspeed=21.0, kappa=0.02, gamma=0.11)
        self.assertLess(t["residual"], 1e-10)
        u, v, w = t["state"][3:6]
        self.assertAlmostEqual(np.sqrt(u * u + v * v + w * w), 21.0, places=9)
        self.assertAlmostEqual(t["alpha"], np.arctan2(w, u), places=12)
        cli = subprocess.run([BINARY, "trim", "--aircraft", "configs/aircraft/cz150_surrogate.yaml",
                              "--airspeed", "21", "--kappa", "0.02", "--gamma", "0.11"],
                             capture_output=True, text=True, check=True, cwd=SOURCE).stdout
        line = [x for x in cli.splitlines() if x.startswith("command:")][0]
        cmd = [float(x) for x in line.split("[")[1].split("]")[0].split(",")]
        np.testing.assert_allclose(t["command"], cmd, rtol=1e-10, atol=1e-12)
        stuck = hyperrl.trim(airspeed=21.0, stuck="rudder", lam=0.25)
        self.assertEqual(stuck["stuck"], "rudder")
        self.assertNotEqual(stuck["beta"], 0.0)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
