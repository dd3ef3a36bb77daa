# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo_hybrids.yml); protocol.yml keys: {"eval_freq": 25000, "eval_episodes": 4, "hybrid": "residual_guidance"}
# run: {"budget_timesteps": 1000000, "timesteps": 1003520, "wall_time_s": 1545.3, "stages": 1, "wall_time_per_stage_s": [1545.3], "command": "mavsoccer train MAVWaypoint-v0 --algo ppo --hybrid residual_guidance --config agents/configs/ppo_hybrids.yml --seed 2 --runs-dir /work/runs --checkpoint-every 100000 --no-progress"}
mavsoccer/MAVWaypoint-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)
