"""Gymnasium front ends of hyperrl.FlightVecEnv (docs/python.md, "Gymnasium").

- FlightVectorEnv(gymnasium.vector.VectorEnv): N aircraft, same-step autoreset
  (metadata["autoreset_mode"]), final_obs/final_info as Gymnasium's same-step mode has them.
- FlightEnv(gymnasium.Env): one aircraft, for gymnasium.make and the env checkers.
- NormalizeObservation: running normalisation for a same-step vector env (Gymnasium's own
  vector NormalizeObservation takes next-step autoreset only); it normalises final_obs too.
- The ids "hyperrl/Flight-v0" (make and make_vec, vector_entry_point), registered on import.

Both envs put λ in the observation by default (conditioning="obs": 40 entries, as the project's
MLP sees them), so that a plain policy is not blind to the failure; "info" gives FlightVecEnv's
34 entries with λ in info["lam"], "dict" a Dict space {"obs", "lam"}. Every other keyword goes to
hyperrl.FlightVecEnv (config, overrides, seed, protocol, threads, episodes, first,
nonfinite_actions).
"""
try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper
    from gymnasium.vector.utils import batch_space
except ImportError as e:  # Debian 12 has no package for Gymnasium
    raise ImportError("hyperrl.gym needs gymnasium (1.x): install it, or put its source on "
                      "PYTHONPATH; hyperrl itself imports without it") from e
import numpy as np

from ._front import VectorFront

ENV_ID = "hyperrl/Flight-v0"


def single_space(front):
    """The single observation space of a front's conditioning."""
    layout = front.single_layout()
    if isinstance(layout, dict):
        return spaces.Dict({k: spaces.Box(-1.0, 1.0, shape, np.float32)
                            for k, shape in layout.items()})
    return spaces.Box(-1.0, 1.0, layout, np.float32)


def action_space(front):
    return spaces.Box(-1.0, 1.0, front.env.action_shape, np.float32)


def _no_render(render_mode):
    if render_mode is not None:
        raise ValueError(f"render_mode {render_mode!r}: hyperrl renders nothing live; fly an "
                         "episode with `hyperrl fly ... --trace` and plot it (tools/plot_trace.py)")


class FlightVectorEnv(VectorEnv):
    """N CZ-150 aircraft on seeded paths as a Gymnasium vector env (same-step autoreset).

    reset(seed=k) starts the episode set keyed by k at its first episode; reset() continues after
    every episode started so far; options={"reset_mask": m} starts the next episode in rows m.
    Row r runs episode first + r + jN of the set (not Gymnasium's seed + i per sub-env).
    copy=False returns views of the env's buffers (overwritten by the next step).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs=64, *, conditioning="obs", copy=True, render_mode=None,
                 **kwargs):
        _no_render(render_mode)
        self._front = VectorFront(num_envs, conditioning=conditioning, copy=copy, **kwargs)
        self.num_envs = num_envs
        self.render_mode = None
        self.single_observation_space = single_space(self._front)
        self.single_action_space = action_space(self._front)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    @property
    def core(self):
        """The hyperrl.FlightVecEnv underneath (names, scales, episode set, state)."""
        return self._front.env

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)  # np_random
        return self._front.reset(seed=seed, options=options)

    def step(self, actions):
        return self._front.step(actions)

    def close_extras(self, **kwargs):
        self._front = None


class FlightEnv(gymnasium.Env):
    """One CZ-150 aircraft (a FlightVectorEnv of one row) as a Gymnasium env.

    An episode's end returns its last observation; the row has already started the next episode,
    which the next reset() (without a seed) returns. reset() in the middle of an episode abandons
    it and starts the next one; reset(seed=k) restarts the set keyed by k.
    """

    metadata = {"render_modes": []}

    def __init__(self, *, conditioning="obs", render_mode=None, **kwargs):
        _no_render(render_mode)
        kwargs.pop("num_envs", None)
        self._front = VectorFront(1, conditioning=conditioning, copy=True, **kwargs)
        self.render_mode = None
        self.observation_space = single_space(self._front)
        self.action_space = action_space(self._front)
        self._next = None  # (obs, info) of the episode the row started when the last one ended
        self._started = False

    @property
    def core(self):
        return self._front.env

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"reset: unknown options {sorted(options)}")
        if seed is None and self._next is not None:
            out, self._next = self._next, None
            return out
        if seed is None and self._started:
            obs, info = self._front.reset(options={"reset_mask": np.ones(1, dtype=bool)})
        else:
            obs, info = self._front.reset(seed=seed)
        self._started, self._next = True, None
        return self._one(obs), {"lam": info["lam"][0]}

    def step(self, action):
        a = np.asarray(action, dtype=np.float32).reshape(1, -1)
        obs, rew, term, trunc, info = self._front.step(a)
        if "final_obs" in info:  # the info of the episode's last step: its λ and its record
            self._next = (self._one(obs), {"lam": info["lam"][0]})
            obs_out = info["final_obs"][0]
            out_info = {k: v[0] for k, v in info["final_info"].items() if not k.startswith("_")}
        else:
            obs_out, out_info = self._one(obs), {"lam": info["lam"][0]}
        return obs_out, float(rew[0]), bool(term[0]), bool(trunc[0]), out_info

    def _one(self, obs):
        if isinstance(obs, dict):
            return {k: v[0] for k, v in obs.items()}
        return obs[0]


class NormalizeObservation(VectorWrapper):
    """Normalises a same-step vector env's observations, and its info["final_obs"] with the same
    statistics, to zero mean and unit variance per entry (running Welford estimates over every
    observation returned, epsilon 1e-8, as Gymnasium's NormalizeObservation). Box spaces only.
    update_running_mean=False freezes the statistics (evaluation)."""

    def __init__(self, env, epsilon=1e-8):
        super().__init__(env)
        if not isinstance(env.single_observation_space, spaces.Box):
            raise TypeError("NormalizeObservation: a Box observation space (conditioning 'obs' or "
                            "'info')")
        shape = env.single_observation_space.shape
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape, np.float32)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)
        self.mean = np.zeros(shape, np.float64)
        self.var = np.ones(shape, np.float64)
        self.count = epsilon
        self.epsilon = epsilon
        self.update_running_mean = True

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        return self._normalise(obs, update=True), info

    def step(self, actions):
        obs, rew, term, trunc, info = self.env.step(actions)
        if "final_obs" in info:
            info = dict(info)
            final = info["final_obs"].copy()
            for r in np.flatnonzero(info["_final_obs"]):
                final[r] = self._normalise(final[r][None, :], update=False)[0]
            info["final_obs"] = final
        return self._normalise(obs, update=True), rew, term, trunc, info

    def _normalise(self, obs, update):
        if update and self.update_running_mean:
            b_mean, b_var, b_n = obs.mean(axis=0), obs.var(axis=0), obs.shape[0]
            delta, total = b_mean - self.mean, self.count + b_n
            self.mean = self.mean + delta * b_n / total
            m2 = self.var * self.count + b_var * b_n + delta ** 2 * self.count * b_n / total
            self.var, self.count = m2 / total, total
        return ((obs - self.mean) / np.sqrt(self.var + self.epsilon)).astype(np.float32)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="hyperrl.gym:FlightEnv",
                       vector_entry_point="hyperrl.gym:FlightVectorEnv")
