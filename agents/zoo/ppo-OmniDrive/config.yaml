ppo:
  env_kwargs: {}
  eval_episodes: 10
  eval_freq: 30000
  hyperparams:
    batch_size: 256
    ent_coef: 0.0
    gae_lambda: 0.9
    gamma: 0.95
    learning_rate: 0.0003
    n_epochs: 10
    n_steps: 256
  n_envs: 8
  n_timesteps: 600000
  normalize:
    gamma: 0.95
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -2.0
    net_arch:
    - 64
    - 64
  selfplay: {}
  vec_env: dummy
