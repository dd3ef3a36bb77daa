# PPO hyper-parameters of the skill_formation hybrid (agents/skill_team.py), RL Baselines3 Zoo's
# format. Train with
#   mavsoccer train OmniSoccer5v5-v0 --algo ppo --hybrid skill_formation \
#       --config agents/configs/ppo_skill_formation.yml
# One policy for the whole team chooses one of 8 formations (FORMATIONS: each names every
# robot's scripted skill; a categorical action, every formation equally likely at the start) at
# 5 Hz (a decision = 6 camera frames; a 30 s match = 150 decisions), against scripted_team, on
# the goals plus 0.05 per metre of ball advance. 40k decisions are about 270 matches.
# This recipe, seeds 0 and 1 (the zoo's ppo-skill_formation-OmniSoccer5v5), 40,200 decisions
# each in 2,312 s and 2,329 s (39 min, the two sharing the machine's two cores): on 40
# validation matches (20 a side, seeds from 3,000,000) against scripted_team +0.30 [+0.05,
# +0.55] and +0.35 [+0.05, +0.63] goals a match. Seed 0 settled on a keeper with pressers
# (keep, scripted, chase, chase, support 23 % of its decisions; keep + four chasers 23 %), seed 1
# on the scripted team with two extra pressers (33 %) or two markers (32 %). Leaderboard (20
# held-out seeds a side) against scripted_team: +0.33 [+0.07, +0.57] on the current world, +0.34
# [+0.16, +0.51] with 40 a side; +0.60 [+0.33, +0.88] on the world before free substeps (the
# same policy; trajectories apart from round-off on). Fixed formations on 20 held-out seeds a
# side (before free substeps): two extra pressers +0.83, a defender, a wing and a presser
# +0.63; the learned choice is not ahead of the best fixed formation.
# Tried first, the formations as 8 Gaussian scores with the best-scored taken (log_std 0), seed
# 0, 40,200 decisions (34 min): on 40 validation matches (20 a side, seeds from 3,000,000)
# +0.25 [-0.03, +0.55] goals a match against scripted_team, its choices still spread over every
# formation (27 % the scripted team's, 25 % the two markers').
mavsoccer/OmniSoccer5v5-v0:
  n_timesteps: !!float 4e4
  policy: MlpPolicy
  n_envs: 1
  env_kwargs: {match_seconds: 30.0}
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 600
  batch_size: 150
  n_epochs: 10
  gamma: 0.97
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"
