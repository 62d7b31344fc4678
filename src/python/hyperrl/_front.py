"""The vector front end that hyperrl.gym and hyperrl.sb3 share, with no third-party import.

It puts λ where the caller's policy wants it (`conditioning`), copies what a caller may keep
(`copy`), and lays the step's info out as Gymnasium's same-step autoreset does: `final_obs` (an
object array, the ended rows' last observations), `final_info` (the ended episodes' records, one
array per field) and a `_key` mask beside each. The contract test (test/python/test_module.py,
`FrontContract`) checks this layout without Gymnasium; docs/python.md describes it.
"""
import numpy as np

from ._hyperrl import FlightVecEnv

#: Where λ goes: "info" (obs [N, 34], λ in info["lam"], as FlightVecEnv and the project's
#: hypernetworks take it), "obs" (obs [N, 40] = the 34 entries then λ, as the project's MLP sees
#: them), "dict" ({"obs": [N, 34], "lam": [N, 6]}).
CONDITIONINGS = ("info", "obs", "dict")


class VectorFront:
    """FlightVecEnv with conditioning, copies and Gymnasium's same-step info layout."""

    def __init__(self, num_envs, conditioning="info", copy=True, **kwargs):
        if conditioning not in CONDITIONINGS:
            raise ValueError(f"conditioning must be one of {', '.join(CONDITIONINGS)}, "
                             f"got {conditioning!r}")
        self.env = FlightVecEnv(num_envs, **kwargs)
        self.num_envs = num_envs
        self.conditioning = conditioning
        self.copy = bool(copy)
        self.obs_dim = self.env.observation_shape[0]
        self.lam_dim = self.env.lam_shape[0]

    # ---- layout ---------------------------------------------------------------------------------
    def single_layout(self):
        """The single observation's layout: a shape tuple, or {"obs": shape, "lam": shape}.
        Every entry is float32 in [-1, 1] (observations are clipped, λ holds 0/1 flags and
        deflections in [-1, 1])."""
        if self.conditioning == "obs":
            return (self.obs_dim + self.lam_dim,)
        if self.conditioning == "dict":
            return {"obs": (self.obs_dim,), "lam": (self.lam_dim,)}
        return (self.obs_dim,)

    def observation(self, obs, lam):
        """The batched observation of the env's obs and λ arrays, as the conditioning lays it."""
        if self.conditioning == "obs":
            return np.concatenate([obs, lam], axis=1)
        if self.conditioning == "dict":
            return {"obs": obs.copy() if self.copy else obs, "lam": lam.copy() if self.copy else lam}
        return obs.copy() if self.copy else obs

    def row(self, obs_row, lam_row):
        """One row's observation (always a copy: it outlives the next step)."""
        if self.conditioning == "obs":
            return np.concatenate([obs_row, lam_row])
        if self.conditioning == "dict":
            return {"obs": obs_row.copy(), "lam": lam_row.copy()}
        return obs_row.copy()

    # ---- the Gymnasium vector API ---------------------------------------------------------------
    def reset(self, seed=None, options=None):
        # FlightVecEnv checks the options (reset_mask is the one it takes)
        obs, raw = self.env.reset(seed=seed, options=options)
        return self.observation(obs, raw["lam"]), {"lam": self._keep(raw["lam"])}

    def step(self, actions):
        obs, rew, term, trunc, raw = self.env.step(np.asarray(actions))
        info = {"lam": self._keep(raw["lam"])}
        ended = raw["episodes"]
        if ended:
            info.update(self.final(raw, ended))
        return (self.observation(obs, raw["lam"]), self._keep(rew), self._keep(term),
                self._keep(trunc), info)

    def final(self, raw, ended):
        """final_obs, final_info and their masks for the episodes that ended in this step."""
        n = self.num_envs
        done = raw["_final_obs"]  # the ended rows (a fresh array each step)
        final_obs = np.full(n, None, dtype=object)
        # the info the ended episodes' last step would have returned: its λ, then its record
        lam = np.zeros((n, self.lam_dim), dtype=np.float32)
        for r in np.flatnonzero(done):
            final_obs[r] = self.row(raw["final_obs"][r], raw["final_lam"][r])
            lam[r] = raw["final_lam"][r]
        final_info = {"lam": lam, "_lam": done.copy()}
        for key, value in ended[0].items():
            if key == "row":
                continue
            if isinstance(value, (bool, int, float)):
                arr = np.zeros(n, dtype=type(value))
            else:
                arr = np.full(n, None, dtype=object)
            for e in ended:
                arr[e["row"]] = e[key]
            final_info[key] = arr
            final_info["_" + key] = done.copy()
        return {"final_obs": final_obs, "_final_obs": done, "final_info": final_info,
                "_final_info": done.copy()}

    def _keep(self, a):
        return a.copy() if self.copy else a
