# RL Zoo3 sac.yml entry of this run (from agents/configs/sac.yml); protocol.yml keys: {"eval_freq": 20000, "eval_episodes": 4}
# run: {"budget_timesteps": 200000, "timesteps": 200000, "wall_time_s": 5445.8, "stages": 1, "wall_time_per_stage_s": [5445.8], "command": "mavsoccer train MAVWaypoint-v0 --algo sac --seed 2 --runs-dir /work/runs --checkpoint-every 20000 --no-progress"}
mavsoccer/MAVWaypoint-v0:
  n_timesteps: 200000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
  learning_rate: 0.0003
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: dict(net_arch=[128, 128])
