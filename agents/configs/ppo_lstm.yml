# RecurrentPPO (sb3-contrib) hyper-parameters for the mavsoccer envs in RL Baselines3 Zoo's own
# format (rl_zoo3 hyperparams/ppo_lstm.yml: the zoo's name for it; `mavsoccer train --algo
# recurrent_ppo` reads this file). See ppo.yml for how to train, protocol.yml for our budget.
mavsoccer/MAVWaypoint-v0:
  n_timesteps: !!float 5e5
  policy: MlpLstmPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  policy_kwargs: "dict(lstm_hidden_size=64, net_arch=[64], log_std_init=-0.5)"

mavsoccer/OmniGoTo-v0:
  n_timesteps: !!float 6e5
  policy: MlpLstmPolicy
  n_envs: 8
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  policy_kwargs: "dict(lstm_hidden_size=64, net_arch=[64], log_std_init=-1.0)"
