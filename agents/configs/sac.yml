# SAC hyper-parameters for the mavsoccer envs in RL Baselines3 Zoo's own format (rl_zoo3
# hyperparams/sac.yml); see ppo.yml for how to train, protocol.yml for our validation budget.

# Rewards are small per step (progress ~0.025) beside the -50 crash penalty: without reward
# normalisation SAC's entropy term swamped them (return ~2 after 200k steps).
mavsoccer/MAVWaypoint-v0:
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  learning_rate: !!float 3e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[128, 128])"

mavsoccer/OmniDrive-v0:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_starts: 2000
  buffer_size: 100000
  batch_size: 256
  gamma: 0.95
  policy_kwargs: "dict(net_arch=[128, 128])"
