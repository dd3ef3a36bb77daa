ppo:
  env_kwargs:
    match_seconds: 30.0
    reward:
      ball_approach: 0.2
      ball_progress: 1.0
      goal: 1.0
  eval_episodes: 5
  eval_freq: 200000
  hyperparams:
    batch_size: 1280
    ent_coef: 0.0
    gae_lambda: 0.95
    gamma: 0.99
    learning_rate: 0.0003
    n_epochs: 5
    n_steps: 512
  n_envs: 1
  n_timesteps: 2000000
  normalize:
    gamma: 0.99
    norm_obs: true
    norm_reward: true
  policy: MlpPolicy
  policy_kwargs:
    activation_fn: tanh
    log_std_init: -0.5
    net_arch:
    - 128
    - 128
  selfplay:
    anchor_opponent: scripted_team
    anchor_prob: 0.3
    eval_matches: 2
    eval_opponent: scripted_team
    n_games: 2
    pool_size: 5
    snapshot_every: 200000
    warmup_opponent: idle
    warmup_timesteps: 800000
  vec_env: dummy
