#!/usr/bin/env python3
"""A short PPO in plain PyTorch (CleanRL's continuous-action PPO, one file) that trains on
hyperrl.FlightVecEnv: an MLP actor-critic on [obs, λ], GAE, clipped surrogate, Adam (docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/ppo_cleanrl_style.py \
        --total-timesteps 300000

It prints the mean return of the episodes that ended in each iteration. --check exits 1 unless the
mean return of the last fifth of the iterations beats the first fifth by --min-gain (CTest runs it
so). Unlike CleanRL it bootstraps time-limit truncations from the final observation, as SB3 and
`hyperrl train` do. This is an example of driving the env from Python, not hyperrl's trainer:
`hyperrl train experiments/mlp.yaml` is the reference implementation.
"""
import argparse
import time

import numpy as np
import torch
import torch.nn as nn

import hyperrl


def mlp(n_in, n_out, out_gain):
    layers = [nn.Linear(n_in, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, n_out)]
    for layer in layers:
        if isinstance(layer, nn.Linear):
            nn.init.orthogonal_(layer.weight, np.sqrt(2.0))
            nn.init.zeros_(layer.bias)
    nn.init.orthogonal_(layers[-1].weight, out_gain)
    return nn.Sequential(*layers)


class Agent(nn.Module):
    def __init__(self, n_in, n_act, log_std_init):
        super().__init__()
        self.actor = mlp(n_in, n_act, 0.01)
        self.critic = mlp(n_in, 1, 1.0)
        self.log_std = nn.Parameter(torch.full((n_act,), log_std_init))

    def value(self, x):
        return self.critic(x).squeeze(-1)

    def dist(self, x):
        return torch.distributions.Normal(self.actor(x), self.log_std.exp())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--total-timesteps", type=int, default=300_000)
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--num-steps", type=int, default=64)
    ap.add_argument("--minibatch-size", type=int, default=1024)
    ap.add_argument("--epochs", type=int, default=5)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--gae-lambda", type=float, default=0.95)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--vf-coef", type=float, default=0.5)
    ap.add_argument("--max-grad-norm", type=float, default=0.5)
    ap.add_argument("--log-std-init", type=float, default=-1.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="env worker threads")
    ap.add_argument("--config", default=None, help="YAML file with an env: section")
    ap.add_argument("--check", action="store_true", help="exit 1 unless the return improved")
    ap.add_argument("--min-gain", type=float, default=1.2, help="last/first return ratio for --check")
    args = ap.parse_args()

    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    env = hyperrl.FlightVecEnv(args.num_envs, config=args.config, seed=args.seed,
                               threads=args.threads)
    n, T = args.num_envs, args.num_steps
    n_in = env.observation_shape[0] + env.lam_shape[0]
    agent = Agent(n_in, env.action_shape[0], args.log_std_init)
    opt = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)

    x_buf = torch.zeros(T, n, n_in)
    a_buf = torch.zeros(T, n, env.action_shape[0])
    logp_buf, r_buf, v_buf, done_buf = (torch.zeros(T, n) for _ in range(4))

    obs, info = env.reset()
    # views of the env's buffers: torch sees every step's observation without a copy
    obs_t, lam_t = torch.from_numpy(obs), torch.from_numpy(info["lam"])
    x = torch.cat([obs_t, lam_t], 1)
    iterations = args.total_timesteps // (n * T)
    history = []
    t0 = time.time()
    for it in range(1, iterations + 1):
        frac = 1.0 - (it - 1.0) / iterations
        opt.param_groups[0]["lr"] = frac * args.lr
        returns = []
        for t in range(T):
            with torch.no_grad():
                d = agent.dist(x)
                a = d.sample()
                x_buf[t], a_buf[t] = x, a
                logp_buf[t], v_buf[t] = d.log_prob(a).sum(-1), agent.value(x)
            _, rew, term, trunc, info = env.step(a.numpy())
            r = torch.from_numpy(rew).clone()
            if trunc.any():  # bootstrap a time limit from the observation it ended on
                rows = torch.from_numpy(np.flatnonzero(trunc))
                fx = torch.cat([torch.from_numpy(info["final_obs"]), torch.from_numpy(info["final_lam"])], 1)
                with torch.no_grad():
                    r[rows] += args.gamma * agent.value(fx[rows])
            r_buf[t] = r
            done_buf[t] = torch.from_numpy(term | trunc).float()
            x = torch.cat([obs_t, lam_t], 1)
            returns += [e["return"] for e in info["episodes"]]
        # GAE(λ)
        with torch.no_grad():
            next_v = agent.value(x)
            adv = torch.zeros(T, n)
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nv = next_v if t == T - 1 else v_buf[t + 1]
                nonterm = 1.0 - done_buf[t]
                delta = r_buf[t] + args.gamma * nv * nonterm - v_buf[t]
                last = delta + args.gamma * args.gae_lambda * nonterm * last
                adv[t] = last
            ret = adv + v_buf
        bx, ba, blogp = x_buf.reshape(T * n, -1), a_buf.reshape(T * n, -1), logp_buf.reshape(-1)
        badv, bret = adv.reshape(-1), ret.reshape(-1)
        for _ in range(args.epochs):
            for mb in torch.randperm(T * n).split(args.minibatch_size):
                d = agent.dist(bx[mb])
                ratio = (d.log_prob(ba[mb]).sum(-1) - blogp[mb]).exp()
                a_mb = (badv[mb] - badv[mb].mean()) / (badv[mb].std() + 1e-8)
                pg = -torch.min(ratio * a_mb, ratio.clamp(1 - args.clip, 1 + args.clip) * a_mb).mean()
                vf = 0.5 * (agent.value(bx[mb]) - bret[mb]).pow(2).mean()
                loss = pg + args.vf_coef * vf
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                opt.step()
        mean_ret = float(np.mean(returns)) if returns else float("nan")
        history.append(mean_ret)
        print("iteration %3d  steps %8d  episodes %4d  mean return %7.2f  std %.3f  %.0f steps/s" % (
            it, it * n * T, len(returns), mean_ret, agent.log_std.exp().mean().item(),
            it * n * T / (time.time() - t0)), flush=True)

    k = max(1, len(history) // 5)
    first = np.nanmean(history[:k])
    last = np.nanmean(history[-k:])
    print("mean episode return: first %d iterations %.2f, last %d iterations %.2f (x%.2f)" % (
        k, first, k, last, last / first))
    if args.check and not last >= args.min_gain * first:
        raise SystemExit("check: the return did not improve by x%.2f" % args.min_gain)


if __name__ == "__main__":
    main()
