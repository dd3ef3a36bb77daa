# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo.yml); protocol.yml keys: {"eval_freq": 30000, "eval_episodes": 10}
# run: {"budget_timesteps": 600000, "timesteps": 600064, "wall_time_s": 734.8, "stages": 1, "wall_time_per_stage_s": [734.8], "command": "mavsoccer train OmniDrive-v0 --algo ppo --seed 1 --runs-dir /work/runs --checkpoint-every 100000 --no-progress"}
mavsoccer/OmniDrive-v0:
  n_timesteps: 600000
  policy: MlpPolicy
  n_envs: 8
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.95
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: 0.0003
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)
