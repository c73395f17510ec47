# Fig. 4-5 of the paper: Version 1 (Eqs. 2-3), R = 0.5 m, Omega = 0.06 rad/s, a stationary
# cooperating target. Three robots at the start; a fourth joins at t = 200 s; one is
# kidnapped at t = 310 s and another at t = 600 s, leaving a 1 m wide dipole.
#
# Gains. The slowest phase mode of Eq. (3) decays at K_phi (1 - cos(2 pi / n)) (the
# Appendix spectrum): 1.5 K_phi for n = 3, K_phi for n = 4, 2 K_phi for n = 2. With
# K_phi = 0.1 1/s a joining robot's phase error shrinks by e^-8 in the 80 s left before the
# next event. K_rho = 0.1 1/s brings a robot from 1.5 m to the circle in about 50 s at a
# reference speed of at most K_rho (rho0 - R) = 0.1 m/s, well inside the 0.3 m/s wheel limit.
# The DFL poles (K_p = 1, K_d = 2: a double pole at -1) are ten times faster than the planner.
name: paper-fig4
description: Version 1 encirclement of a stationary target with a join and two kidnaps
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
  cooperating: true
robots:
  - {id: 1, pose: [1.2, 0.4, 2.5], active: true}
  - {id: 2, pose: [-0.6, 1.1, -0.3], active: true}
  - {id: 3, pose: [-0.3, -1.0, 1.0], active: true}
  - {id: 4, pose: [1.3, -1.1, 3.0], active: false}
events:
  - {time: 200.0, kind: join, robot: 4}
  - {time: 310.0, kind: kidnap, robot: 2}
  - {time: 600.0, kind: kidnap, robot: 3}
