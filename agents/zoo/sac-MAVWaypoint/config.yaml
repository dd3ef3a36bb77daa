sac:
  env_kwargs: {}
  eval_episodes: 4
  eval_freq: 20000
  hyperparams:
    batch_size: 256
    buffer_size: 200000
    gamma: 0.99
    gradient_steps: 1
    learning_rate: 0.0003
    learning_starts: 5000
    tau: 0.005
    train_freq: 1
  n_envs: 1
  n_timesteps: 200000
  normalize:
    gamma: 0.99
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 128
    - 128
  selfplay: {}
  vec_env: dummy
