# @package _global_
# Verification: a closed elastic membrane released as an ellipse in a fully periodic box relaxes,
# oscillating, toward the circle of the same area (radius sqrt(a b) = 0.25).  IBAMR's
# examples/IB/explicit/ex0 geometry: the unit box, rho = 1, mu = 0.01 (nu = 0.01), semi-axes
# 0.35 and 0.25^2 / 0.35 = 0.178571, zero-rest-length links of stiffness K / ds with K = 1,
# points half a cell apart.  Dimensionless units (SI names, unit values).
# Grid: N x N with scene.domain.Nx = Nz = N (64 here).  dt: auto takes half the membrane's
# stiffness bound, 4.2e-3 s at N = 64: stable, but euler's O(dt) error then loses 0.55 % of the
# area by t = 3.  The accuracy studies take IBAMR's step, dt = 0.016 / N (2.5e-4 at N = 64:
# 0.08 %; studies/ellipse, studies/work_precision).  The membrane observer records its
# enclosed area and semi-axes on the metrics axis.
defaults:
  - override /breakage: none

duration: 3.0

spring:
  G: null
  k: 1.0            # K: membrane stiffness per unit length; kappa = K / ds in 2D

observers:
  metrics:
    interval: 0.005  # resolves the oscillation (period ~ 0.3)

scene:
  name: relaxing_ellipse
  domain:
    kind: box
    Lx: 1.0
    H: 1.0
    Nx: 64
    Nz: 64
  fluid:
    rho: 1.0
    nu: 0.01
    advection: true
  lid:
    U: null
    times: null
    values: null
    omega: null       # rad/s: with U, an oscillating ceiling U sin(omega t)
    stress: null      # Pa: instead of a speed, a stress-controlled ceiling (creep)
    stress_until: null  # s: the stress removed then (recovery)
  initial_flow: rest
  bodies:
    ellipse:
      kind: membrane
      center: [0.5, 0.5]
      semi_axes: [0.35, 0.17857142857142858]
      spacing: 0.5      # grid cells between points
      rest_length: 0.0  # zero-rest-length links: the membrane is under tension
