# Fig. 6 of the paper: encirclement of a moving target. The paper reports satisfactory
# results "as long as the speed of the target remains at least one order of magnitude
# smaller than that of the robots". Here 4 robots circle at R Omega = 0.05 m/s while the
# target walks an L-shaped path at 0.005 m/s, a tenth of that. The tracker does not know the
# target's velocity: it acts on it as a disturbance (steady tracking error about
# v_target K_d / K_p = 1 cm).
name: paper-fig6
description: Version 1 encirclement of a target moving at a tenth of the robots' speed
duration: 600.0
dt: 0.05
seed: 0
record_every: 2
planner:
  version: 1
  R: 0.5
  K_rho: 0.1
  K_phi: 0.1
  Omega: 0.1
tracker:
  Kp: 1.0
  Kd: 2.0
target:
  waypoints:
    - [0.0, 0.0, 0.0]
    - [100.0, 0.0, 0.0]
    - [300.0, 1.0, 0.0]
    - [500.0, 1.0, 1.0]
robots:
  - {id: 1, pose: [1.2, 0.4, 2.5]}
  - {id: 2, pose: [-0.6, 1.1, -0.3]}
  - {id: 3, pose: [-0.3, -1.0, 1.0]}
  - {id: 4, pose: [1.0, -1.1, 3.0]}
