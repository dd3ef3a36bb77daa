# The 5v5 team: one policy shared by the team's five robots (agents/selfplay.py): a curriculum that
# starts against the idle team (where pushing the ball pays), then plays a pool of its own
# snapshots with the scripted team as the anchor. Timesteps count robot steps (5 per game frame
# and game); 2M took 13 min here. Neither this recipe nor a warm-up against the scripted team
# learns to score in 2M steps (leaderboard round robin: +0.10 vs idle, 0.00 vs random, -4.60 vs
# scripted; the scripted-warm-up run: -0.25, 0.00, -5.25 over 2 seeds a side). Matches of 30 s;
# the shaping terms are the parallel env's documented RewardConfig (training only: the
# leaderboard scores goals).
ppo:
  n_timesteps: !!float 2e6
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  env_kwargs:
    match_seconds: 30.0
    reward: {goal: 1.0, ball_progress: 1.0, ball_approach: 0.2}
  hyperparams: {n_steps: 512, batch_size: 1280, n_epochs: 5, gamma: 0.99, gae_lambda: 0.95,
                learning_rate: !!float 3e-4, ent_coef: 0.0}
  policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -0.5}
  eval_freq: 200000
  selfplay:
    n_games: 2
    warmup_opponent: idle
    warmup_timesteps: 800000
    anchor_opponent: scripted_team
    eval_opponent: scripted_team
    snapshot_every: 200000
    pool_size: 5
    anchor_prob: 0.3
    eval_matches: 2
