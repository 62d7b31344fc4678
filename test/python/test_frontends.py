"""Tests of the Python front ends (docs/python.md, "Gymnasium", "Stable-Baselines3").

usage: test_frontends.py BUILD_PYTHON_DIR
The contract tests (spaces, dtypes, same-step autoreset, final_info, seeding, copies) always run:
they check hyperrl._front, which the Gymnasium and SB3 classes wrap, without either library.
The conformity tests run Gymnasium's and Stable-Baselines3's own checkers, wrappers and PPO
against the front ends; they are skipped, with a message, when those libraries are not importable
(Debian 12 packages neither: put their public sources on PYTHONPATH to run them).
"""
import importlib.util
import sys
import unittest

import numpy as np

BUILD = sys.argv[1]
sys.path.insert(0, BUILD)
import hyperrl  # noqa: E402
from hyperrl._front import VectorFront  # noqa: E402

HAVE_GYM = importlib.util.find_spec("gymnasium") is not None
HAVE_SB3 = HAVE_GYM and importlib.util.find_spec("stable_baselines3") is not None


def fly(front, steps, seed, scale=1.5):
    """Seeded random actions beyond ±1 (so that training episodes end at 25 m often)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        out.append(front.step(rng.uniform(-scale, scale, (front.num_envs, 4)).astype(np.float32)))
    return out


class FrontContract(unittest.TestCase):
    def test_layouts(self):
        for cond, shape in (("info", (5, 34)), ("obs", (5, 40))):
            f = VectorFront(5, conditioning=cond, seed=2)
            obs, info = f.reset()
            self.assertEqual((obs.shape, obs.dtype), (shape, np.float32))
            self.assertEqual(f.single_layout(), shape[1:])
            self.assertEqual(info["lam"].shape, (5, 6))
            if cond == "obs":  # the 34 entries, then λ
                np.testing.assert_array_equal(obs[:, 34:], info["lam"])
        f = VectorFront(5, conditioning="dict", seed=2)
        obs, info = f.reset()
        self.assertEqual(f.single_layout(), {"obs": (34,), "lam": (6,)})
        self.assertEqual((obs["obs"].shape, obs["lam"].shape), ((5, 34), (5, 6)))
        with self.assertRaises(ValueError):
            VectorFront(2, conditioning="lambda")

    def test_same_step_autoreset_and_final_info(self):
        f = VectorFront(6, conditioning="obs", seed=3)
        raw = VectorFront(6, conditioning="info", copy=False, seed=3)  # the same stream, as views
        f.reset()
        raw.reset()
        rng = np.random.default_rng(4)
        ended = 0
        for _ in range(400):
            a = rng.uniform(-1.5, 1.5, (6, 4)).astype(np.float32)
            obs, rew, term, trunc, info = f.step(a)
            robs, rrew, rterm, rtrunc, rinfo = raw.step(a)
            self.assertEqual((rew.dtype, term.dtype, trunc.dtype), (np.float32, bool, bool))
            done = term | trunc
            self.assertEqual("final_obs" in info, bool(done.any()))
            if not done.any():
                continue
            ended += int(done.sum())
            np.testing.assert_array_equal(info["_final_obs"], done)
            np.testing.assert_array_equal(info["_final_info"], done)
            self.assertEqual(info["final_obs"].dtype, object)
            fi = info["final_info"]
            for r in range(6):
                if not done[r]:
                    self.assertIsNone(info["final_obs"][r])
                    continue
                # the ended episode's last observation and λ, not the next episode's first
                final = info["final_obs"][r]
                self.assertEqual(final.shape, (40,))
                self.assertFalse(np.array_equal(final, obs[r]))
                np.testing.assert_array_equal(final[34:], fi["lam"][r])
                self.assertTrue(fi["_maxpe"][r] and fi["_cause"][r])
                self.assertEqual(fi["cause"][r], "path_error" if term[r] else "time_limit")
            # obs is the first observation of the next episode, as the raw env has it
            np.testing.assert_array_equal(obs[:, :34], robs)
            self.assertEqual(set(fi) >= {"index", "return", "length", "mpe", "maxpe", "cause",
                                         "scenario", "actuator", "lam_bar", "departed", "lam"},
                             True)
            for k in [k for k in fi if not k.startswith("_")]:
                self.assertEqual(len(fi[k]), 6, k)
                self.assertIn("_" + k, fi)
        self.assertGreater(ended, 10)

    def test_copies(self):
        kept = VectorFront(3, seed=1)
        views = VectorFront(3, seed=1, copy=False)
        a, _ = kept.reset()
        b, _ = views.reset()
        a0, b0 = a.copy(), b.copy()
        kept.step(np.full((3, 4), 0.5, np.float32))
        views.step(np.full((3, 4), 0.5, np.float32))
        np.testing.assert_array_equal(a, a0)  # a copy keeps its values
        self.assertFalse(np.array_equal(b, b0))  # a view is overwritten by the next step

    def test_seeding(self):
        f = VectorFront(2, seed=9)
        o1, _ = f.reset(seed=11)
        o1 = o1.copy()
        fly(f, 3, seed=0)
        o2, _ = f.reset(seed=11)
        np.testing.assert_array_equal(o1, o2)
        o3, _ = f.reset()  # continues: the next episodes, not the same ones
        self.assertFalse(np.array_equal(o1, o3))
        with self.assertRaises(ValueError):
            f.reset(options={"mask": np.ones(2, bool)})


@unittest.skipUnless(HAVE_GYM, "gymnasium is not importable (put its source on PYTHONPATH)")
class Gymnasium(unittest.TestCase):
    def test_check_env_and_ids(self):
        import gymnasium as gym
        from gymnasium.utils.env_checker import check_env
        import hyperrl.gym as hg
        for cond in ("obs", "info", "dict"):
            env = gym.make("hyperrl/Flight-v0", conditioning=cond)
            check_env(env.unwrapped)
        self.assertEqual(gym.make("hyperrl/Flight-v0").observation_space.shape, (40,))
        vec = gym.make_vec("hyperrl/Flight-v0", num_envs=4)
        self.assertIsInstance(vec.unwrapped, hg.FlightVectorEnv)
        self.assertEqual(vec.observation_space.shape, (4, 40))
        self.assertEqual(vec.action_space.shape, (4, 4))
        self.assertEqual(vec.metadata["autoreset_mode"], gym.vector.AutoresetMode.SAME_STEP)
        self.assertEqual(vec.spec.id, "hyperrl/Flight-v0")
        self.assertIsNone(vec.render_mode)
        vec.reset(seed=3)
        self.assertIsNotNone(vec.np_random)
        vec.close()
        self.assertTrue(vec.closed)
        with self.assertRaises(ValueError):
            hg.FlightVectorEnv(2, render_mode="human")

    def test_single_env_episode_end(self):
        import hyperrl.gym as hg
        env = hg.FlightEnv(seed=2)
        obs, info = env.reset(seed=2)
        rng = np.random.default_rng(0)
        for _ in range(2000):
            obs, rew, term, trunc, info = env.step(rng.uniform(-1.5, 1.5, 4).astype(np.float32))
            if term or trunc:
                break
        self.assertTrue(term or trunc)
        self.assertIn(info["cause"], ("path_error", "time_limit"))
        np.testing.assert_array_equal(obs[34:], info["lam"])
        nxt, _ = env.reset()  # the episode the row started when this one ended
        self.assertFalse(np.array_equal(nxt, obs))
        self.assertEqual(env.core.episodes.first, 0)

    def test_record_episode_statistics(self):
        # without metadata["autoreset_mode"] most of its returns were wrong
        import warnings
        from gymnasium.wrappers.vector import ClipAction, RecordEpisodeStatistics
        import hyperrl.gym as hg

        def wrong(venv):
            """(episodes, episodes whose recorded return or length differs from the env's)"""
            env = RecordEpisodeStatistics(ClipAction(venv))
            env.reset(seed=1)
            rng = np.random.default_rng(2)
            n = bad = 0
            for _ in range(1500):
                _, _, _, _, info = env.step(rng.uniform(-2, 2, (8, 4)).astype(np.float32))
                for r in np.flatnonzero(info.get("_episode", [])):
                    ref = info["final_info"]["return"][r]
                    n += 1
                    bad += (abs(info["episode"]["r"][r] - ref) > 1e-4 * max(1.0, abs(ref)) or
                            info["episode"]["l"][r] != info["final_info"]["length"][r])
            return n, bad

        n, bad = wrong(hg.FlightVectorEnv(8, seed=1))
        self.assertGreater(n, 50)
        self.assertEqual(bad, 0)
        # the negative control: the same env without its autoreset metadata
        blind = hg.FlightVectorEnv(8, seed=1)
        blind.metadata = {"render_modes": []}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.assertGreater(wrong(blind)[1], n // 2)

    def test_dict_info_to_list(self):
        # info["episodes"] was a list, which DictInfoToList cannot take
        from gymnasium.wrappers.vector import DictInfoToList
        import hyperrl.gym as hg
        env = DictInfoToList(hg.FlightVectorEnv(4, seed=2))
        env.reset(seed=2)
        rng = np.random.default_rng(1)
        ended = 0
        for _ in range(400):
            _, _, term, trunc, infos = env.step(rng.uniform(-2, 2, (4, 4)).astype(np.float32))
            self.assertEqual(len(infos), 4)
            for r in range(4):
                self.assertEqual(infos[r]["lam"].shape, (6,))
                self.assertEqual("final_info" in infos[r], bool(term[r] or trunc[r]))
                if "final_info" in infos[r]:
                    ended += 1
                    self.assertIn(infos[r]["final_info"]["cause"], ("path_error", "time_limit"))
                    self.assertEqual(infos[r]["final_obs"].shape, (40,))
        self.assertGreater(ended, 5)

    def test_rescale_action(self):
        from gymnasium.wrappers.vector import RescaleAction
        import hyperrl.gym as hg
        scaled = RescaleAction(hg.FlightVectorEnv(3, seed=4), min_action=0.0, max_action=1.0)
        plain = hg.FlightVectorEnv(3, seed=4)
        scaled.reset(seed=4)
        plain.reset(seed=4)
        rng = np.random.default_rng(5)
        for _ in range(50):
            u = rng.uniform(0, 1, (3, 4)).astype(np.float32)
            a, *_ = scaled.step(u)
            b, *_ = plain.step((2.0 * u - 1.0).astype(np.float32))
            np.testing.assert_allclose(a, b, atol=1e-5)

    def test_normalize_observation(self):
        # Gymnasium's vector NormalizeObservation takes next-step autoreset only; hyperrl.gym's
        # normalises final_obs with the statistics its obs had
        from gymnasium.wrappers.vector import NormalizeObservation as GymNormalize
        import hyperrl.gym as hg
        with self.assertRaises(ValueError):
            GymNormalize(hg.FlightVectorEnv(2))
        env = hg.NormalizeObservation(hg.FlightVectorEnv(8, seed=6))
        raw = hg.FlightVectorEnv(8, seed=6)
        env.reset(seed=6)
        raw.reset(seed=6)
        rng = np.random.default_rng(7)
        checked = 0
        for _ in range(300):
            a = rng.uniform(-1.5, 1.5, (8, 4)).astype(np.float32)
            mean, std = env.mean.copy(), np.sqrt(env.var + env.epsilon)
            _, _, _, _, info = env.step(a)
            _, _, _, _, rinfo = raw.step(a)
            for r in np.flatnonzero(info.get("_final_obs", [])):
                np.testing.assert_allclose(info["final_obs"][r], (rinfo["final_obs"][r] - mean) / std,
                                           rtol=1e-5, atol=1e-5)
                checked += 1
        self.assertGreater(checked, 5)
        self.assertLess(np.abs(env.mean).max(), 1.0)


@unittest.skipUnless(HAVE_SB3, "stable_baselines3 is not importable (put its source on PYTHONPATH)")
class StableBaselines3(unittest.TestCase):
    def test_check_env(self):
        from stable_baselines3.common.env_checker import check_env
        import hyperrl.gym as hg
        check_env(hg.FlightEnv(), warn=True)

    def test_rollout_buffer_pairs_each_observation_with_its_action(self):
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import VecEnvWrapper
        import hyperrl.sb3 as hs
        torch.set_num_threads(1)

        class Record(VecEnvWrapper):
            def __init__(self, venv):
                super().__init__(venv)
                self.obs, self.act = [], []

            def reset(self):
                o = self.venv.reset()
                self.obs.append(o.copy())
                return o

            def step_async(self, actions):
                self.act.append(np.array(actions))
                self.venv.step_async(actions)

            def step_wait(self):
                o, r, d, i = self.venv.step_wait()
                self.obs.append(o.copy())
                return o, r, d, i

        def pairs(adapter):
            env = Record(adapter)
            model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=0,
                        device="cpu")
            model.learn(total_timesteps=128)  # one rollout; the buffer is flattened env-major
            b = model.rollout_buffer
            flat = lambda x: np.stack(x[:32]).swapaxes(0, 1).reshape(128, -1)  # noqa: E731
            return (np.array_equal(b.observations, flat(env.obs)),
                    np.allclose(np.clip(b.actions, -1, 1), flat(env.act)))

        self.assertEqual(pairs(hs.FlightVecEnv(4, seed=3)), (True, True))
        # the negative control: handing SB3 the env's views pairs action t with observation t + 1
        views = hs.FlightVecEnv(4, seed=3, conditioning="info")
        views._front.copy = False
        self.assertEqual(pairs(views), (False, True))

    def test_terminal_observation_and_episode(self):
        import hyperrl.sb3 as hs
        env = hs.FlightVecEnv(4, seed=8)
        env.seed(8)
        env.reset()
        rng = np.random.default_rng(3)
        seen = 0
        for _ in range(600):
            env.step_async(rng.uniform(-1.5, 1.5, (4, 4)).astype(np.float32))
            obs, rew, dones, infos = env.step_wait()
            for r in np.flatnonzero(dones):
                i = infos[r]
                self.assertEqual(i["terminal_observation"].shape, (40,))
                self.assertFalse(np.array_equal(i["terminal_observation"], obs[r]))
                self.assertEqual(i["TimeLimit.truncated"], i["hyperrl"]["cause"] == "time_limit")
                self.assertAlmostEqual(i["episode"]["r"], i["hyperrl"]["return"])
                seen += 1
        self.assertGreater(seen, 5)
        self.assertEqual(env.get_attr("render_mode"), [None] * 4)
        self.assertEqual(env.env_is_wrapped(object), [False] * 4)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
