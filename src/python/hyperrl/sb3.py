"""A Stable-Baselines3 VecEnv over hyperrl.FlightVecEnv (docs/python.md, "Stable-Baselines3").

SB3 keeps the observation a step returns (`_last_obs`) and pairs it with the action chosen from
it after the next step has run, so this adapter always hands SB3 copies, never the env's views.
An ended row's info carries SB3's keys: `terminal_observation` (its last observation, for the
bootstrap of a truncated episode), `TimeLimit.truncated` and `episode` ({"r", "l", "t"}, as
SB3's Monitor writes it), plus `hyperrl`, the episode's record (MPE, MaxPE, cause, failure, ...).

λ is in the observation by default (conditioning="obs": 40 entries, as the project's MLP sees
them; "dict" gives a Dict space for MultiInputPolicy, "info" the 34 entries alone). Every other
keyword goes to hyperrl.FlightVecEnv. VecEnv.seed(k) keys the next reset's episode set by k.
"""
try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as e:
    raise ImportError("hyperrl.sb3 needs stable_baselines3 (2.x) and gymnasium: install them, or "
                      "put their sources on PYTHONPATH") from e
import time

import numpy as np

from ._front import VectorFront
from .gym import action_space, single_space


class FlightVecEnv(VecEnv):
    """N CZ-150 aircraft as a Stable-Baselines3 VecEnv (auto-reset, copies, SB3's info keys)."""

    def __init__(self, num_envs=64, *, conditioning="obs", **kwargs):
        self._front = VectorFront(num_envs, conditioning=conditioning, copy=True, **kwargs)
        self.render_mode = None
        self._actions = None
        self._t0 = time.perf_counter()
        super().__init__(num_envs, single_space(self._front), action_space(self._front))

    @property
    def core(self):
        """The hyperrl.FlightVecEnv underneath."""
        return self._front.env

    def reset(self):
        seed = self._seeds[0]
        obs, _ = self._front.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions):
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self):
        obs, rew, term, trunc, info = self._front.step(self._actions)
        infos = [{} for _ in range(self.num_envs)]
        if "final_obs" in info:
            fi, now = info["final_info"], round(time.perf_counter() - self._t0, 6)
            for r in np.flatnonzero(info["_final_obs"]):
                infos[r] = {
                    "terminal_observation": info["final_obs"][r],
                    "TimeLimit.truncated": bool(trunc[r] and not term[r]),
                    "episode": {"r": float(fi["return"][r]), "l": int(fi["length"][r]), "t": now},
                    "hyperrl": {k: v[r] for k, v in fi.items() if not k.startswith("_")},
                }
        return obs, rew, term | trunc, infos

    def close(self):
        self._front = None

    def _attr_owner(self, attr_name):
        return self if attr_name in ("render_mode",) else self._front.env

    def get_attr(self, attr_name, indices=None):
        value = getattr(self._attr_owner(attr_name), attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError(f"set_attr({attr_name!r}): the rows of one hyperrl env share their "
                             "settings; make a new env with other overrides")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        # one batched env: the method runs once, its result is every index's
        result = getattr(self._front.env, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]
