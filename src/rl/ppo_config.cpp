// The `ppo:` section (rules and cross-field checks). SB3 PPO semantics: docs/model.md §9.
#include "hyperrl/rl/ppo_config.h"

#include "hyperrl/config/config.h"

namespace hyperrl::rl {

void PpoConfig::visit(config::Visitor& v) {
  v.field("n_envs", n_envs, config::range(1, 1 << 20));
  v.field("n_steps", n_steps, config::range(1, 1 << 20));
  v.field("batch_size", batch_size, config::range(2, 1 << 24));
  v.field("n_epochs", n_epochs, config::range(1, 1000));
  v.field("lr", lr, config::open_closed(0.0, 1.0));
  v.field("lr_schedule", lr_schedule, config::one_of({"constant", "linear"}));
  v.field("adam_eps", adam_eps, config::positive());
  v.field("gamma", gamma, config::open_closed(0.0, 1.0));
  v.field("reward_scale", reward_scale, config::positive());
  v.field("gae_lambda", gae_lambda, config::range(0.0, 1.0));
  v.field("clip_range", clip_range, config::positive());
  v.field("clip_range_vf", clip_range_vf, config::non_negative());
  v.field("ent_coef", ent_coef, config::non_negative());
  v.field("bound_coef", bound_coef, config::non_negative());
  v.field("caps_temporal", caps_temporal, config::non_negative());
  v.field("caps_spatial", caps_spatial, config::non_negative());
  v.field("caps_sigma", caps_sigma, config::positive());
  v.field("vf_coef", vf_coef, config::non_negative());
  // passed to torch as a float: at most 1e30 (1e39 overflowed into an internal error)
  v.field("max_grad_norm", max_grad_norm, config::open_closed(0.0, 1e30));
  v.field("target_kl", target_kl, config::non_negative());
  v.field("normalize_advantage", normalize_advantage);
  v.field("total_timesteps", total_timesteps, config::at_least(1));
  v.field("eval_every", eval_every, config::non_negative());
  v.field("checkpoint_every", checkpoint_every, config::non_negative());
  v.field("rollout_inference", rollout_inference, config::one_of({"fast", "torch"}));
  v.field("fused_update", fused_update);
  if (v.reading() && rollout_size() > (int64_t{1} << 31))
    v.fail("n_steps", "n_envs * n_steps = " + std::to_string(rollout_size()) +
                          " steps per rollout is more than 2^31; make one of them smaller");
  if (v.reading() && static_cast<int64_t>(batch_size) > rollout_size())
    v.fail("batch_size", "must not exceed n_envs * n_steps = " + std::to_string(rollout_size()) +
                             ", got " + std::to_string(batch_size));
}

}  // namespace hyperrl::rl
