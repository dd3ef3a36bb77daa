# TD3 hyper-parameters for the mavsoccer envs in RL Baselines3 Zoo's own format (rl_zoo3
# hyperparams/td3.yml); see ppo.yml for how to train, protocol.yml for our validation budget.
mavsoccer/MAVWaypoint-v0:
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: !!float 1e-3
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  policy_kwargs: "dict(net_arch=[128, 128])"
