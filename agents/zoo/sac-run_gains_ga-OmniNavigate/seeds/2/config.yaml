# RL Zoo3 sac.yml entry of this run (from agents/configs/sac_hybrids.yml); protocol.yml keys: {"eval_freq": 1000, "eval_episodes": 10, "hybrid": "run_gains_ga"}
# run: {"budget_timesteps": 4000, "timesteps": 4000, "wall_time_s": 1056.8, "stages": 1, "wall_time_per_stage_s": [1056.8], "command": "mavsoccer train OmniNavigate-v0 --algo sac --hybrid run_gains_ga --config agents/configs/sac_hybrids.yml --seed 2 --runs-dir /work/runs --checkpoint-every 500 --no-progress"}
mavsoccer/OmniNavigate-v0:
  n_timesteps: 4000
  policy: MlpPolicy
  learning_rate: 0.001
  buffer_size: 4000
  learning_starts: 200
  batch_size: 128
  gamma: 0.0
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  policy_kwargs: dict(net_arch=[64, 64])
