# Fig. 3 of the paper: the reference trajectories of the flow of (2),(3) only (the robots
# ride their references exactly), 6 robots from a generic start, target at the origin.
name: paper-fig3
description: Version 1 reference trajectories of 6 robots from a generic start
duration: 60.0
dt: 0.05
seed: 0
reference_only: true
planner:
  version: 1
  R: 1.0
  K_rho: 0.2
  K_phi: 0.4
  Omega: 0.1
target:
  position: [0.0, 0.0]
robots:
  - {id: 1, pose: [2.6, 0.5, 0.0]}
  - {id: 2, pose: [1.4, 2.2, 0.0]}
  - {id: 3, pose: [0.9, 2.9, 0.0]}
  - {id: 4, pose: [-2.4, 1.6, 0.0]}
  - {id: 5, pose: [-1.2, -2.7, 0.0]}
  - {id: 6, pose: [2.0, -1.9, 0.0]}
radio:
  range: 10.0
