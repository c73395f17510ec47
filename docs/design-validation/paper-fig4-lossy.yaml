description: Version 1 encirclement of a stationary target with a join and two kidnaps
dt: 0.05
duration: 700.0
events:
- kind: join
  robot: 4
  time: 200.0
- kind: kidnap
  robot: 2
  time: 310.0
- kind: kidnap
  robot: 3
  time: 600.0
localization:
  detector: {}
  filter:
    registration: {}
  frames: {}
  identification: {}
  laser: {}
  odometry: {}
name: paper-fig4-lossy
planner:
  K_phi: 0.1
  K_rho: 0.1
  Omega: 0.06
  R: 0.5
  version: 1
  xi: {}
radio:
  delay: 0.2
  loss: 0.3
  multihop: true
  range: 3.0
record_every: 2
reference_only: false
robot:
  body_diameter: 0.13
  max_wheel_speed: 0.3
  wheel_base: 0.089
robots:
- active: true
  id: 1
  pose:
  - 1.2
  - 0.4
  - 2.5
- active: true
  id: 2
  pose:
  - -0.6
  - 1.1
  - -0.3
- active: true
  id: 3
  pose:
  - -0.3
  - -1.0
  - 1.0
- active: false
  id: 4
  pose:
  - 1.3
  - -1.1
  - 3.0
seed: 0
target:
  cooperating: true
  position:
  - 0.0
  - 0.0
tracker:
  Kd: 2.0
  Kp: 1.0
  xi_min: 0.005
world:
  clutter: []
  false_features: []
