"""The fixed-wing MAV of Beard (2007), "State Estimation for Micro Air Vehicles".

Modules (imported on use; this package imports nothing, so ``import mavsoccer.envs`` stays
light):

- ``params`` — Aerosonde constants (mavsim ``aerosonde_parameters.py``) as a frozen dataclass.
- ``dynamics`` — quaternion 6-DOF in pure scalar functions: air data, forces and moments with
  the propeller model, derivatives, RK4.
- ``trim`` — mavsim's trim problem and the Ch. 5 transfer-function coefficients.
- ``wind`` — steady wind and Dryden gusts; ``sensors`` — gyros, accelerometers, pressures,
  1 Hz GPS with a Gauss–Markov bias (mavsim legacy noise levels).
- ``autopilot`` — successive loop closure with gains from the book's formulas.
- ``flight`` — one aircraft: truth, wind, sensors, estimator (``mavsoccer.estimators``) and
  autopilot at 100 Hz; ``manoeuvre`` — the chapter's test manoeuvre.
- ``compiled`` — the same dynamics, gusts, sensors and autopilot compiled with numba, on
  arrays (the estimators' counterpart is ``mavsoccer.estimators.compiled``); ``batch`` — N
  aircraft flown by one compiled 100 Hz loop (``FlightBatch``).
- ``mission`` — seeded waypoint missions; ``waypoint_batch`` — the waypoint task for N
  aircraft (reward, capture, observation); ``waypoint_env`` — ``mavsoccer/MAVWaypoint-v0``
  (``MAVWaypointEnv``, N = 1); ``vector_env`` — its batched ``VectorEnv``; ``render`` —
  flight pictures.
"""
