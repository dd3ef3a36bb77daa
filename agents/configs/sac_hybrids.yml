# SAC hyper-parameters for the hybrids that SAC trains (agents/hybrids.py), RL Baselines3 Zoo's
# format (env id -> entry). Train with
#   mavsoccer train OmniDrive-v0 --algo sac --hybrid run_residual_som \
#       --config agents/configs/sac_hybrids.yml
# The validation budget is the env's sac entry in protocol.yml.

# run_residual_som: a correction of the Kohonen map's (vx, vy), at most 0.09 m/s per axis, chosen
# once per run from the run's first observation and held (a contextual bandit: one step an
# episode, its return the env's reward plus 10 x the scored drift angle, DriveDriftShaping).
# gamma is 0 because every episode is one step (nothing is ever bootstrapped; the wrapper
# terminates each run). SAC's critic fits the return of (observation, correction) from its
# replay buffer, which reuses every 3 s run many times; PPO with the same one-step episodes
# (8 envs, 64-step rollouts, lr 1e-3) got worse than the map over 10k runs on 50 validation
# seeds (mean drift 0.75 deg against 0.61), while SAC was ahead after 6k (0.42 deg).
# This recipe, 30k runs, on the previous map (the chord calibration with the neighbourhood held;
# 24 min a seed), on 50 validation seeds (3000-3049) against that map's mean 0.61 / IQM 0.45 deg:
# seeds 0, 1, 2 mean 0.320, 0.323, 0.311 deg, paired mean -0.288 [-0.406, -0.181], -0.285
# [-0.396, -0.178], -0.297 [-0.424, -0.187]. Retrained on the current map (the steady
# calibration, a shrinking neighbourhood; 32, 32, 30 min a seed, three runs sharing the two
# cores), against its mean 0.368 / IQM 0.267 deg: seeds 0, 1, 2 mean 0.289, 0.308, 0.299 deg
# (IQM 0.212, 0.243, 0.241), paired mean -0.079 +- 0.050, -0.060 +- 0.051, -0.069 +- 0.054
# (95 % normal intervals). Shipped as sac-run_residual_som-OmniDrive.
mavsoccer/OmniDrive-v0:
  n_timesteps: !!float 3e4
  policy: MlpPolicy
  normalize: false
  learning_rate: !!float 1e-3
  buffer_size: 30000
  learning_starts: 500
  batch_size: 256
  gamma: 0.0
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"

# run_gains_ga: the GA planner's cruise speed (x 1/2 to 2), clearance (x 1/1.4 to 1.4) and
# look-ahead (x 1/2 to 2), chosen once per run from its first observation and held; one step an
# episode, its return the env's (progress, the success bonus, 0.1 a contact) minus 5 a contact.
# Undiscounted, that return does not pay for hurrying. 4k runs (18-23 min a seed, two runs
# sharing the two cores), on 100 validation seeds (3000-3099) against ga_navigate's 0.39
# collisions in 4.21 s: seeds 0, 1, 2 collide 0.21, 0.10, 0.24 times (paired -0.18 +- 0.20,
# -0.29 +- 0.17, -0.15 +- 0.18), reach every goal, and take 6.19, 5.44, 5.72 s. Seed 0 at 1.5k
# runs: 0.12 collisions in 6.35 s. The planner held at 0.42 m clearance and 1.0 m/s collides
# 0.06 times in 5.89 s on the same seeds. Shipped as sac-run_gains_ga-OmniNavigate.
mavsoccer/OmniNavigate-v0:
  n_timesteps: !!float 4e3
  policy: MlpPolicy
  normalize: false
  learning_rate: !!float 1e-3
  buffer_size: 4000
  learning_starts: 200
  batch_size: 128
  gamma: 0.0
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  policy_kwargs: "dict(net_arch=[64, 64])"
