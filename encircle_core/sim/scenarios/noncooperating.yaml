# As paper-fig4 (Version 1, R = 0.5 m, Omega = 0.06 rad/s; 3 robots, a 4th joining at
# 200 s, kidnaps at 310 s and 600 s), with a NON-cooperating target (Sec. 3 of the paper):
# the target carries the same marker but neither scans nor talks. Each robot identifies
# it as the persistent robot-like feature that no teammate's registration explains, and
# rotates its neighbours' phases into its own frame by mutual localization
# (encircle_core/localization/target.py). Gains as in paper-fig4.
name: noncooperating
description: paper-fig4 with a silent (non-cooperating) target
duration: 700.0
dt: 0.05
seed: 0
record_every: 2
planner:
  version: 1
  R: 0.5
  K_rho: 0.1
  K_phi: 0.1
  Omega: 0.06
tracker:
  Kp: 1.0
  Kd: 2.0
  xi_min: 0.005
robot:
  wheel_base: 0.089
  max_wheel_speed: 0.3
  body_diameter: 0.13
radio:
  range: 3.0
  multihop: true
target:
  position: [0.0, 0.0]
  cooperating: false
robots:
  - {id: 1, pose: [1.2, 0.4, 2.5], active: true}
  - {id: 2, pose: [-0.6, 1.1, -0.3], active: true}
  - {id: 3, pose: [-0.3, -1.0, 1.0], active: true}
  - {id: 4, pose: [1.3, -1.1, 3.0], active: false}
events:
  - {time: 200.0, kind: join, robot: 4}
  - {time: 310.0, kind: kidnap, robot: 2}
  - {time: 600.0, kind: kidnap, robot: 3}
