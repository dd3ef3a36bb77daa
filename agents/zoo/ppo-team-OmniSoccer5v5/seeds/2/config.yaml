# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo.yml); protocol.yml keys: {"eval_freq": 200000, "eval_episodes": 5, "selfplay": {"n_games": 2, "warmup_opponent": "idle", "warmup_timesteps": 800000, "anchor_opponent": "scripted_team", "eval_opponent": "scripted_team", "snapshot_every": 200000, "pool_size": 5, "anchor_prob": 0.3, "eval_matches": 2}}
# run: {"budget_timesteps": 2000000, "timesteps": 2001920, "wall_time_s": 2223.6, "stages": 1, "wall_time_per_stage_s": [2223.6], "command": "mavsoccer train OmniSoccer5v5-v0 --algo ppo --seed 2 --runs-dir /work/runs --checkpoint-every 200000 --no-progress"}
mavsoccer/OmniSoccer5v5-v0:
  n_timesteps: 2000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
  env_kwargs:
    match_seconds: 30.0
    reward:
      goal: 1.0
      ball_progress: 1.0
      ball_approach: 0.2
  n_steps: 512
  batch_size: 1280
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=-0.5)
