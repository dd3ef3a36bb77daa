# PPO hyper-parameters for the residual hybrids (agents/hybrids.py), RL Baselines3 Zoo's format
# (env id -> entry). Train with
#   mavsoccer train MAVWaypoint-v0 --algo ppo --hybrid residual_guidance \
#       --config agents/configs/ppo_hybrids.yml
# The validation budget is the env's ppo entry in protocol.yml.

# residual_guidance: a bounded correction of the guidance law's roll, pitch and airspeed
# commands, rewarded for progress and minus the true cross-track distance per 100 m. The policy
# starts at zero (the guidance law's own flight) with small exploration noise (std e^-1 of a
# residual whose 1 is 15 deg of roll). A first run of this recipe on 4 envs cut the validation
# cross-track from 8.5 m to 7.8 m in 200k steps.
mavsoccer/MAVWaypoint-v0:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)"

# residual_som: an additive correction of the Kohonen map's command (at most 0.06 m/s per
# body axis, 0.12 rad/s; hybrids.py), on the env's reward plus 10 x the scored drift angle
# (hybrids.DriveDriftShaping). With the map driving open loop on robot 0 its drift is a fixed
# function of the commanded direction and speed, so the residual has to find a correction that
# holds for the whole run. 400k steps took 8 min a seed, two seeds sharing the two cores.
# Tried, 50 validation seeds (3000-3049) against som (drift mean 0.61 deg, IQM 0.45):
# - additive, 0.15 m/s and 0.3 rad/s, on the env's reward alone: no gain in 150k steps;
# - this recipe, seeds 0, 1: mean 0.49 and 0.51 deg, paired mean -0.12 [-0.24, -0.01] and
#   -0.10 [-0.22, +0.02], paired IQM -0.03 [-0.13, +0.06] and -0.06 [-0.19, +0.04];
# - this recipe for 1.2M steps (25 min, two seeds sharing the cores), seeds 0, 1: mean 0.62
#   and 0.46 deg, paired mean +0.01 [-0.10, +0.11] and -0.15 [-0.28, -0.05], paired IQM +0.04
#   [-0.05, +0.14] and -0.08 [-0.19, +0.01]: longer training spreads the seeds, not better;
# - a turning residual (planar "rotate": at most 4 deg of turn, 5 % of stretch; a fixed
#   velocity is a large angle at 0.3 m/s and a small one at 1.2 m/s), 1.2M steps (41 min on a
#   shared core), seeds 0, 1: mean 0.58 and 0.53 deg, paired IQM +0.00 [-0.07, +0.08] and
#   -0.00 [-0.11, +0.08];
# - the same with gSDE exploration (Raffin, Kober and Stulp, "Smooth Exploration for Robotic
#   Reinforcement Learning", CoRL 2021; log_std -2, noise redrawn every 90 steps, one episode,
#   540-step rollouts), so that a correction holds over a run instead of per-frame noise that
#   the robot's inertia averages away; 600k steps (24 min), seeds 0, 1: worse, mean 1.25 and
#   0.90 deg, paired IQM +0.64 [+0.52, +0.78] and +0.37 [+0.25, +0.49].
mavsoccer/OmniDrive-v0:
  n_timesteps: !!float 4e5
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)"

# residual_odometry: the odometry go-to controller's command turned and stretched (planar
# "stretch", hybrids.py), on the env's reward plus minus 1/60 per frame outside the tolerance
# and minus 10 per metre of overshoot (hybrids.GoToSettleShaping).
# Tried first, an additive correction (0.6 m/s, 0.6 rad/s): a run with exploration noise e^-1
# (0.22 m/s at the residual's scale) and 512-step rollouts showed no gain in its deterministic
# validation over 100k steps (1.98 throughout); then these hyper-parameters (less noise, more
# frequent updates), 300k steps (13 min), on 40 validation seeds against odometry_goto: settle
# time IQM 1.59 s against 1.65 s (paired mean +0.26 s [-0.06, +0.73]: two runs never settled),
# final error 1.9 cm against 0.95 cm: not better, so not in the zoo.
# Then this recipe, the planar "stretch" residual (hybrids.py: turn <= 0.15 rad, speed 0.4-1.6x, omega
# 0.5-1.5x; a constant 1.5x omega alone cuts the mean settle time on 30 validation seeds from
# 1.57 s to 1.53 s, a constant speed stretch overshoots by 4-15 cm), 600k steps (22 min on a
# shared core), seed 0: the training episodes did not shorten (61-62 frames throughout, the
# policy's std falling from 0.20 to 0.11); on 40 validation seeds settle IQM 1.59 s against
# odometry_goto's 1.61 (paired IQM -0.03 [-0.09, +0.04]), overshoot 1.3 cm against 0, final
# error 1.2 cm against 1.0: not better, not in the zoo. What did settle sooner is scheduling the
# controller's gains instead of correcting its command: gains_odometry, agents/configs/ppo_gains.yml.
mavsoccer/OmniGoTo-v0:
  n_timesteps: !!float 6e5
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
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.6)"

# residual_ga: a bounded sidestep (0.6 m/s, 0.3 rad/s) on the GA planner's way-point follower,
# on the env's reward plus minus 1 per new contact (hybrids.NavigateCollisionShaping).
# Tried (seed 0, 501,760 steps, 35 min on a shared core; leaderboard's 50 held-out episodes):
# success 1.00, collisions 0.34 [0.18, 0.54] against ga_navigate's 0.42 [0.20, 0.68]; paired by
# seed -0.08 [-0.38, +0.22] (not shown), time -0.08 s [-0.21, -0.00]. Not shipped: one seed, and
# the primary metric's interval holds zero. On 50 validation seeds (3000-3049) the same run is
# behind the planner: 0.58 collisions against ga_navigate's 0.24, paired +0.34 [+0.02, +0.70].
# Then the same recipe with a per-frame charge for coming near (1/30 x (1 - gap / 0.2 m) per
# obstacle closer than 0.2 m, true gap between the robots' hulls, beside the contact charge),
# seed 0, 501,760 steps (20 min): 0.42 collisions on the validation seeds, paired +0.18
# [-0.12, +0.50], success 1.00, time 4.11 s against 4.21 s. Not better than the planner.
mavsoccer/OmniNavigate-v0:
  n_timesteps: !!float 5e5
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

# skill_team (agents/skill_team.py): one policy for the whole team choosing each robot's skill
# of the scripted team at 5 Hz (a decision = 6 camera frames; a 30 s match = 150 decisions),
# against scripted_team, on the goals plus 0.05 per metre of ball advance. The deterministic
# policy starts as the scripted team (SCRIPTED_PRIOR); a match costs about 13 s on one loaded
# core, so 40k decisions (about 270 matches) fit in an hour.
# Tried (seed 0, 40,200 decisions, 53 min on a shared core): the stochastic team lost about
# 0.75 goals a match to scripted_team throughout (no trend over 268 matches); the deterministic
# policy kept the scripted role in 95.5 % of its robot-decisions and played scripted_team to
# +0.10 goals a match over 20 matches, 10 a side: level, the hand-built team's own strength.
# Not shipped. Goals are too sparse a signal for 30 skill scores at this budget.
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
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)"
