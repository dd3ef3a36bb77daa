# PPO hyper-parameters for the mavsoccer envs in RL Baselines3 Zoo's own format (rl_zoo3
# hyperparams/ppo.yml): env id -> the zoo's keys and PPO's arguments. Train with either
#   mavsoccer train OmniGoTo-v0 --algo ppo
#   python -m rl_zoo3.train --algo ppo --env mavsoccer/OmniGoTo-v0 --gym-packages mavsoccer.envs \
#       --conf-file agents/configs/ppo.yml
# What the zoo has no key for (our validation budget, the 5v5 self-play) is in protocol.yml.
# Budgets fit a 2-core machine; every env with its defaults (paper latency, vision and robot
# variation; the MAV in attitude mode on its EKF in light wind), as the leaderboard scores them.

# Attitude mode (roll, pitch and airspeed commands closed by the autopilot's inner loops), EKF
# observations, light wind. 500k steps (19 min) completed 5 of 20 held-out missions; 1.2M
# (49 min) completes all 20. The env runs ~800 steps/s on one core with the EKF on.
mavsoccer/MAVWaypoint-v0:
  n_timesteps: !!float 1.2e6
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
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-0.5)"

# 3 s episodes (90 frames): a short horizon, so gamma 0.95. Actions of a typical command are
# small (0.75 m/s of a 3 m/s scale = 0.25), so the initial exploration noise is small too
# (std e^-2 = 0.14); at e^-1 the policy plateaued at half the naive agent's return.
mavsoccer/OmniDrive-v0:
  n_timesteps: !!float 6e5
  policy: MlpPolicy
  n_envs: 8
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"

# 8 s episodes (240 frames); the policy must learn to stop despite 7 frames of latency, which the
# observation's command history makes learnable.
mavsoccer/OmniGoTo-v0:
  n_timesteps: !!float 6e5
  policy: MlpPolicy
  n_envs: 8
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=-1.0)"

# 15 s episodes (450 frames) among 9 moving robots.
mavsoccer/OmniNavigate-v0:
  n_timesteps: !!float 8e5
  policy: MlpPolicy
  n_envs: 8
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=-1.0)"

# The 5v5 team. `mavsoccer train` trains one policy shared by the team's five robots by self-play
# (agents/selfplay.py, its schedule in protocol.yml); RL Zoo3 itself trains this entry as one
# agent for the whole team against the env's default (idle) opponent. Timesteps count robot
# steps (5 per game frame and game); 2M took 13 min here. Matches of 30 s; the shaping terms are
# the parallel env's documented RewardConfig (training only: the leaderboard scores goals).
mavsoccer/OmniSoccer5v5-v0:
  n_timesteps: !!float 2e6
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs:
    match_seconds: 30.0
    reward: {goal: 1.0, ball_progress: 1.0, ball_approach: 0.2}
  n_steps: 512
  batch_size: 1280
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=-0.5)"
