# Gain-scheduling hybrids (agents/hybrids.py, ResidualSpec(acts_on="gains")): the policy picks,
# every frame, multipliers of a hand-built controller's gains instead of correcting its action.
# `mavsoccer train OmniGoTo-v0 --algo ppo --hybrid gains_odometry --config agents/configs/ppo_gains.yml`

# gains_odometry: the odometry-predicted go-to controller (Pruter et al. 2007, Sect. 4.1) with
# its position gain, braking deceleration and heading gain chosen by the policy from the target
# as seen from the predicted pose; the env's reward plus 6 x GoToSettleShaping (0.1 a frame
# outside the tolerance, 60 a metre of overshoot). Exploration std e^-1 = 0.37 in the policy's
# units: about 1.5x in the position gain, 1.3x in the others, frame to frame.
mavsoccer/OmniGoTo-v0:
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)"

# gains_ga: the GA planner's agent (Pruter et al. 2007, Sect. 5) with its cruise speed, obstacle
# clearance and look-ahead chosen by the policy from the goal and the two nearest obstacles as
# seen from the predicted pose; the env's reward plus 5 x NavigateCollisionShaping with a
# near-miss charge ("navigate_near": 5 a contact, up to 0.5 a frame within 0.2 m).
# Headroom, 100 validation seeds (3000-3099), ga_navigate 0.39 collisions an episode in 4.21 s:
# constant clearance 0.36 m and cruise 1.2 m/s 0.12 (paired -0.27 +- 0.18) in 4.91 s; 0.42 m and
# 1.0 m/s 0.06 (-0.33 +- 0.18) in 5.89 s; cruise 0.8 m/s alone 0.27 in 6.83 s.
# Tried, 300k steps (15-18 min a seed, two seeds side by side), the same 100 seeds:
# - contacts cost 1 each (as residual_ga): seeds 0 and 1 collided 0.47 and 0.36 times (paired
#   +0.08 +- 0.23, -0.03 +- 0.22) in 4.00 and 3.99 s: they learned to drive faster;
# - contacts cost 5 each: 0.45 and 0.47 (+0.06 +- 0.21, +0.08 +- 0.23) in 4.10 and 4.11 s;
# - this recipe (contacts 5, the near-miss charge), seeds 0, 1, 2 (12-13 min each): 0.22, 0.50
#   and 0.38 collisions (paired -0.17 +- 0.17, +0.11 +- 0.27, -0.01 +- 0.20) in 3.99, 4.25 and
#   4.08 s, success 1.00, 0.99, 1.00. Seed 0 alone looked ahead; the three together are level
#   with the planner. Not in the zoo. The policies sped up rather than kept away: the
#   progress reward pays for every frame saved, and contacts stay rare (0.4 an episode).
# - the near-miss charge 3x stronger (near_weight 0.3, up to 1.5 a frame), seeds 0 and 1: 0.56
#   and 0.30 collisions (+0.17 +- 0.27, -0.09 +- 0.20) in 4.18 and 4.29 s. No better.
mavsoccer/OmniNavigate-v0:
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)"
