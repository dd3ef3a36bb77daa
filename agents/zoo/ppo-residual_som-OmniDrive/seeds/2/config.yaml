# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo_hybrids.yml); protocol.yml keys: {"eval_freq": 30000, "eval_episodes": 10, "hybrid": "residual_som"}
# run: {"budget_timesteps": 400000, "timesteps": 401408, "wall_time_s": 578.3, "stages": 1, "wall_time_per_stage_s": [578.3], "command": "mavsoccer train OmniDrive-v0 --algo ppo --hybrid residual_som --config agents/configs/ppo_hybrids.yml --seed 2 --runs-dir /work/runs --checkpoint-every 100000 --no-progress"}
mavsoccer/OmniDrive-v0:
  n_timesteps: 400000
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.95
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-1.0)
