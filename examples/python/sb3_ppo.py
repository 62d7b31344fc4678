#!/usr/bin/env python3
"""Stable-Baselines3's PPO on hyperrl.sb3.FlightVecEnv with hyperrl's shipped PPO settings
(docs/python.md, "Stable-Baselines3").

    PYTHONPATH=build/python:$GYMNASIUM_SRC:$SB3_SRC /usr/bin/python3 examples/python/sb3_ppo.py \
        --total-timesteps 200000 --check

The settings are `hyperrl config experiments/mlp.yaml`'s: 64 envs x 256 steps per rollout, 5
epochs of minibatches of 1024, Adam at 3e-4 annealed linearly to 0, gamma 0.99, GAE 0.95, clip
0.2, value coefficient 0.5, gradient norm 0.5, no entropy bonus, log-std initialised at -1, tanh
MLPs of 64 x 64 for the actor and the critic, on the 40 inputs [obs, λ] (conditioning="obs", as
the project's MLP sees them). It prints SB3's rollout log; --check exits 1 unless the mean return
of the episodes of the last fifth of the rollouts beats the first fifth by --min-gain.
This is an example of using SB3 on the env; `hyperrl train experiments/mlp.yaml` is hyperrl's
trainer (far faster: the update is fused C++).
"""
import argparse

import numpy as np
import torch

import hyperrl.sb3
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback


class Returns(BaseCallback):
    """The mean return of the episodes that ended in each rollout."""

    def __init__(self):
        super().__init__()
        self.per_rollout, self._now = [], []

    def _on_step(self):
        self._now += [i["episode"]["r"] for i in self.locals["infos"] if "episode" in i]
        return True

    def _on_rollout_end(self):
        self.per_rollout.append(float(np.mean(self._now)) if self._now else float("nan"))
        self._now = []


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--total-timesteps", type=int, default=200_000)
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (the env runs on one)")
    ap.add_argument("--check", action="store_true", help="exit 1 unless the return improved")
    ap.add_argument("--min-gain", type=float, default=1.2, help="last/first return ratio for --check")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)

    env = hyperrl.sb3.FlightVecEnv(args.num_envs, seed=args.seed)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=1024, n_epochs=5,
                learning_rate=lambda progress: 3e-4 * progress, gamma=0.99, gae_lambda=0.95,
                clip_range=0.2, ent_coef=0.0, vf_coef=0.5, max_grad_norm=0.5,
                policy_kwargs=dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]),
                                   activation_fn=torch.nn.Tanh),
                seed=args.seed, device="cpu", verbose=0)
    cb = Returns()
    model.learn(total_timesteps=args.total_timesteps, callback=cb)
    r = np.array(cb.per_rollout)
    for k, v in enumerate(r):
        print(f"rollout {k + 1:3d}  steps {(k + 1) * 256 * args.num_envs:8d}  mean return {v:9.2f}")
    fifth = max(1, len(r) // 5)
    first, last = np.nanmean(r[:fifth]), np.nanmean(r[-fifth:])
    print(f"mean return: first fifth {first:.2f}, last fifth {last:.2f}")
    if args.check and not last >= args.min_gain * first:
        raise SystemExit("check: the return did not improve by x%.2f" % args.min_gain)


if __name__ == "__main__":
    main()
