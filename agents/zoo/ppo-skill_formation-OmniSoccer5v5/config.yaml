# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo_skill_formation.yml); protocol.yml keys: {"eval_freq": 6000, "eval_episodes": 4, "hybrid": "skill_formation"}
# run: {"budget_timesteps": 40000, "timesteps": 40200, "wall_time_s": 2312.2, "stages": 1, "wall_time_per_stage_s": [2312.2], "command": "mavsoccer train OmniSoccer5v5-v0 --algo ppo --hybrid skill_formation --config agents/configs/ppo_skill_formation.yml --seed 0 --runs-dir /work/runs --checkpoint-every 6000 --no-progress"}
mavsoccer/OmniSoccer5v5-v0:
  n_timesteps: 40000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.97
  env_kwargs:
    match_seconds: 30.0
  n_steps: 600
  batch_size: 150
  n_epochs: 10
  gamma: 0.97
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh)
