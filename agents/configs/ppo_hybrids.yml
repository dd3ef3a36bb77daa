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

# residual_som: a bounded correction (0.15 m/s, 0.3 rad/s) of the Kohonen map's command, on the
# env's own reward. Every env calibrates the map on its robot at start (about 7 s each).
mavsoccer/OmniDrive-v0:
  n_timesteps: !!float 1.2e6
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

# residual_odometry: a bounded correction (0.6 m/s, 0.6 rad/s) of the odometry go-to
# controller, on the env's reward plus minus 1/60 per frame outside the tolerance and minus 10
# per metre of overshoot (hybrids.GoToSettleShaping). A first run with exploration noise e^-1
# (0.22 m/s at the residual's scale) and 512-step rollouts showed no gain in its deterministic
# validation over 100k steps (1.98 throughout); this one explores less and updates more often.
# Its 300k steps (13 min) on 40 validation seeds against odometry_goto: settle time IQM 1.59 s
# against 1.65 s (paired mean +0.26 s [-0.06, +0.73]: two runs never settled), final error
# 1.9 cm against 0.95 cm: not better, so not in the zoo.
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
# the primary metric's interval holds zero.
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
