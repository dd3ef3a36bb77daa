# RL Zoo3 ppo.yml entry of this run (from agents/configs/ppo.yml); protocol.yml keys: {"eval_freq": 50000, "eval_episodes": 10}
# run: {"budget_timesteps": 800000, "timesteps": 802816, "wall_time_s": 1234.8, "stages": 1, "wall_time_per_stage_s": [1234.8], "command": "mavsoccer train OmniNavigate-v0 --algo ppo --seed 2 --runs-dir /work/runs --checkpoint-every 100000 --no-progress"}
mavsoccer/OmniNavigate-v0:
  n_timesteps: 800000
  policy: MlpPolicy
  n_envs: 8
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  policy_kwargs: dict(net_arch=[128, 128], activation_fn=nn.Tanh, log_std_init=-1.0)
