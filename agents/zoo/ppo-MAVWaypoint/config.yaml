ppo:
  env_kwargs: {}
  eval_episodes: 4
  eval_freq: 25000
  hyperparams:
    batch_size: 256
    clip_range: 0.2
    ent_coef: 0.0
    gae_lambda: 0.95
    gamma: 0.99
    learning_rate: 0.0003
    n_epochs: 10
    n_steps: 1024
  n_envs: 4
  n_timesteps: 1200000
  normalize:
    gamma: 0.99
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -0.5
    net_arch:
    - 64
    - 64
  selfplay: {}
  vec_env: batched
