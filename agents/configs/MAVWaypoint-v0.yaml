# Hyper-parameters for mavsoccer/MAVWaypoint-v0, keyed by algorithm (RL-Zoo layout).
# The task the leaderboard scores: attitude mode (roll, pitch and airspeed commands closed by the
# autopilot's inner loops), EKF observations, light wind - the env's defaults.
# Budgets fit a 2-core machine. vec_env: batched flies the n_envs aircraft as arrays in one
# compiled loop (mavsoccer.envs.mav.vector_env); the same missions as "dummy" for the same seed.
ppo:
  # 500k steps (19 min) completed 5 of 20 held-out missions; 1.2M (49 min on single envs)
  # completes all 20. On the batched env 1.2M took 22.5 min on a machine shared by other jobs,
  # and also completes all 20 (agents/zoo/ppo-MAVWaypoint).
  n_timesteps: !!float 1.2e6
  n_envs: 4
  vec_env: batched
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  hyperparams:
    n_steps: 1024
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: !!float 3e-4
    ent_coef: 0.0
    clip_range: 0.2
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -0.5}
  eval_freq: 25000
  eval_episodes: 4
sac:
  # Rewards are small per step (progress ~0.025) beside the -50 crash penalty: without reward
  # normalisation SAC's entropy term swamped them (return ~2 after 200k steps).
  n_timesteps: !!float 2e5
  n_envs: 1
  vec_env: batched
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  hyperparams:
    learning_rate: !!float 3e-4
    buffer_size: 200000
    learning_starts: 5000
    batch_size: 256
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 1
  policy_kwargs: {net_arch: [128, 128]}
  eval_freq: 20000
  eval_episodes: 4
td3:
  n_timesteps: !!float 2e5
  n_envs: 1
  vec_env: batched
  normalize: {norm_obs: true, norm_reward: false}
  hyperparams:
    learning_rate: !!float 1e-3
    buffer_size: 200000
    learning_starts: 5000
    batch_size: 256
    gamma: 0.99
  policy_kwargs: {net_arch: [128, 128]}
  eval_freq: 20000
  eval_episodes: 4
recurrent_ppo:
  policy: MlpLstmPolicy
  n_timesteps: !!float 5e5
  n_envs: 4
  vec_env: batched
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  hyperparams:
    n_steps: 512
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: !!float 3e-4
  policy_kwargs: {lstm_hidden_size: 64, net_arch: [64], log_std_init: -0.5}
  eval_freq: 25000
  eval_episodes: 4
