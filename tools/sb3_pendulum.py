#!/usr/bin/env python3
"""Stable-Baselines3's PPO on Gymnasium's Pendulum-v1 as the speed table's whole-process Pendulum
row trains it (`hyperrl train experiments/pendulum.yaml --set ppo.n_epochs=2`, RLtools' Pendulum
sizes: 4 envs x 1024 steps, 300 k steps, 64-64 tanh actor and critic, batch 256, 2 epochs, lr 1e-3
constant, gamma 0.9, log std 0; SB3's other defaults), one torch thread: the SB3 line of
tools/speed_table.sh --sb3 (docs/build_and_speed.md §5). Prints the wall time of the training and
of the process, and the last 100 episodes' mean return.

Neither SB3 nor Gymnasium is a dependency of hyperrl: give their source trees (a checkout of
DLR-RM/stable-baselines3 and of Farama-Foundation/Gymnasium) on PYTHONPATH, with Debian's python3:

    PYTHONPATH=SB3_DIR:GYMNASIUM_DIR /usr/bin/python3 tools/sb3_pendulum.py [--seed 1]
"""
import argparse
import sys
import time

START = time.perf_counter()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timesteps", type=int, default=300_000)
    args = ap.parse_args()
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
    except ImportError as e:
        sys.exit(f"sb3_pendulum: {e} (put SB3's and Gymnasium's source trees on PYTHONPATH)")
    torch.set_num_threads(1)
    env = make_vec_env("Pendulum-v1", n_envs=4, seed=args.seed)
    model = PPO("MlpPolicy", env, n_steps=1024, batch_size=256, n_epochs=2, learning_rate=1e-3,
                gamma=0.9, seed=args.seed, device="cpu",
                policy_kwargs=dict(net_arch=dict(pi=[64, 64], vf=[64, 64]),
                                   activation_fn=torch.nn.Tanh))
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    train = time.perf_counter() - t0
    returns = [e["r"] for e in model.ep_info_buffer]
    mean = sum(returns) / len(returns) if returns else float("nan")
    print(f"sb3 pendulum rltools-config: {model.num_timesteps} steps; training {train:.2f} s, "
          f"whole process {time.perf_counter() - START:.2f} s; last {len(returns)} episodes' "
          f"mean return {mean:.1f}")


if __name__ == "__main__":
    main()
