"""hyperrl: the batched CZ-150 path-following environment, trim solver, Dryden turbulence and
evaluation sets of the hyperrl framework, without LibTorch (docs/python.md).

The core is the extension `hyperrl._hyperrl`; everything in it is re-exported here. The front ends
for other libraries are submodules that import those libraries only when imported themselves:
`hyperrl.gym` (Gymnasium's VectorEnv and Env, the ids `hyperrl/Flight-v0`) and `hyperrl.sb3`
(a Stable-Baselines3 VecEnv).
"""
from ._hyperrl import (  # noqa: F401
    Autopilot,
    ConfigError,
    EpisodeSet,
    Error,
    FlightVecEnv,
    __version__,
    dryden,
    episodes_csv,
    eval_set,
    summarise,
    trim,
)

__all__ = ["Autopilot", "ConfigError", "EpisodeSet", "Error", "FlightVecEnv", "__version__",
           "dryden", "episodes_csv", "eval_set", "summarise", "trim"]
