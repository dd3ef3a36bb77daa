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
td3:
  mavsoccer/MAVWaypoint-v0: {eval_freq: 20000, eval_episodes: 4}
recurrent_ppo:
  mavsoccer/MAVWaypoint-v0: {eval_freq: 25000, eval_episodes: 4}
  mavsoccer/OmniGoTo-v0: {eval_freq: 50000, eval_episodes: 10}
