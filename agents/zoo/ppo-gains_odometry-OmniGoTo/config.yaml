# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo_gains.yml); protocol.yml keys: {"eval_freq": 50000, "eval_episodes": 10, "hybrid": "gains_odometry"}
# run: {"budget_timesteps": 300000, "timesteps": 300032, "wall_time_s": 301.9, "stages": 1, "wall_time_per_stage_s": [301.9], "command": "mavsoccer train OmniGoTo-v0 --algo ppo --hybrid gains_odometry --config agents/configs/ppo_gains.yml --seed 0 --runs-dir /work/runs --checkpoint-every 50000 --no-progress"}
mavsoccer/OmniGoTo-v0:
  n_timesteps: 300000
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)
