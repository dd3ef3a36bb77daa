# RL Zoo3 sac.yml entry of this run (from agents/configs/sac_hybrids.yml); protocol.yml keys: {"eval_freq": 10000, "eval_episodes": 10, "hybrid": "run_residual_som"}
# run: {"budget_timesteps": 30000, "timesteps": 30000, "wall_time_s": 1812.4, "stages": 1, "wall_time_per_stage_s": [1812.4], "command": "mavsoccer train OmniDrive-v0 --algo sac --hybrid run_residual_som --config agents/configs/sac_hybrids.yml --seed 2 --runs-dir /work/runs2 --checkpoint-every 5000 --no-progress"}
mavsoccer/OmniDrive-v0:
  n_timesteps: 30000
  policy: MlpPolicy
  learning_rate: 0.001
  buffer_size: 30000
  learning_starts: 500
  batch_size: 256
  gamma: 0.0
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: dict(net_arch=[64, 64])
