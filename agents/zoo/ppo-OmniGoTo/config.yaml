ppo:
  env_kwargs: {}
  eval_episodes: 10
  eval_freq: 50000
  hyperparams:
    batch_size: 512
    ent_coef: 0.0
    gae_lambda: 0.95
    gamma: 0.98
    learning_rate: 0.0003
    n_epochs: 10
    n_steps: 512
  n_envs: 8
  n_timesteps: 600000
  normalize:
    gamma: 0.98
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -1.0
    net_arch:
    - 128
    - 128
  selfplay: {}
  vec_env: dummy
