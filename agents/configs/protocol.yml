# What is ours and has no key in RL Zoo3's format: algorithm (our names) -> env id ->
#   eval_freq, eval_episodes: the validation budget of `mavsoccer train` (EvalCallback on seeds
#     from the validation range, never the leaderboard's held-out range; eval_freq counts env
#     steps summed over the training envs, as the zoo's --eval-freq does);
#   selfplay: the 5v5 team's schedule (agents/selfplay.py, SelfPlayConfig).
# The algorithms' hyper-parameters are in <zoo algo>.yml beside this file.
ppo:
  mavsoccer/MAVWaypoint-v0: {eval_freq: 25000, eval_episodes: 4}
  mavsoccer/OmniDrive-v0: {eval_freq: 30000, eval_episodes: 10}
  mavsoccer/OmniGoTo-v0: {eval_freq: 50000, eval_episodes: 10}
  mavsoccer/OmniNavigate-v0: {eval_freq: 50000, eval_episodes: 10}
  # A curriculum that starts against the idle team (where pushing the ball pays), then plays a
  # pool of its own snapshots with the scripted team as the anchor. Neither this recipe nor a
  # warm-up against the scripted team learns to score in 2M steps (leaderboard round robin:
  # +0.10 vs idle, 0.00 vs random, -4.60 vs scripted; the scripted-warm-up run: -0.25, 0.00,
  # -5.25 over 2 seeds a side). Per-robot credit instead of the team's shaping (reward goal 5,
  # own_approach 1, ball_credit 3, spacing 0.02; envs/soccer/rewards.py), same schedule, seed 0:
  # its evaluation against idle (2 matches a side every 200k steps) read 0.00, 0.00, +0.25,
  # +0.25, +0.25, +0.25 goals a match up to 1.2M steps, no better than this recipe; stopped there.
  # Self-play PPO started from the imitation student (agents/imitation.py, default config; its
  # policy weights and observation statistics; a fresh critic; net [256, 256], log_std -1.5, lr
  # 1e-4, clip 0.1; reward goal 5, ball_progress 1, own_approach 0.2, ball_credit 2; idle for 1M
  # steps, then its snapshots with random as the anchor half the time), 2M steps, 19 min, seed 0:
  # its evaluation against idle (4 matches every 200k steps) read 0.00 to +0.38 goals a match,
  # no trend; on 20 validation matches (10 a side) +0.15 [0.00, +0.30] against idle and +0.05
  # [0.00, +0.15] against random, where the student it started from read +0.45 [+0.25, +0.65]
  # and -0.15 [-0.35, +0.05]: fine-tuning lost what imitation gave.
  mavsoccer/OmniSoccer5v5-v0:
    eval_freq: 200000
    selfplay:
      n_games: 2
      warmup_opponent: idle
      warmup_timesteps: 800000
      anchor_opponent: scripted_team
      eval_opponent: scripted_team
      snapshot_every: 200000
      pool_size: 5
      anchor_prob: 0.3
      eval_matches: 2
sac:
  mavsoccer/MAVWaypoint-v0: {eval_freq: 20000, eval_episodes: 4}
  mavsoccer/OmniDrive-v0: {eval_freq: 10000, eval_episodes: 10}
  # A run hybrid (agents/hybrids.py, decides: run) counts one step per episode.
  mavsoccer/OmniNavigate-v0: {eval_freq: 1000, eval_episodes: 10}
td3:
  mavsoccer/MAVWaypoint-v0: {eval_freq: 20000, eval_episodes: 4}
recurrent_ppo:
  mavsoccer/MAVWaypoint-v0: {eval_freq: 25000, eval_episodes: 4}
  mavsoccer/OmniGoTo-v0: {eval_freq: 50000, eval_episodes: 10}
