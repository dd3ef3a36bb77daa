# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo.yml); protocol.yml keys: {"eval_freq": 25000, "eval_episodes": 4}
# run: {"budget_timesteps": 1200000, "timesteps": 1200128, "wall_time_s": 1103.2, "stages": 1, "wall_time_per_stage_s": [1103.2], "command": "mavsoccer train mavsoccer/MAVWaypoint-v0 --algo ppo --seed 1 --runs-dir /work/runs --checkpoint-every 200000 --no-progress"}
mavsoccer/MAVWaypoint-v0:
  n_timesteps: 1200000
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
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-0.5)
