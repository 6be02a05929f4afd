# @package _global_
# The conceptual channel with no bodies: start-up Couette flow, for checking the fluid.
# Steady state after a few H^2/nu = 0.09 s.  dt: auto takes half the lid's one-cell-per-step
# bound (2.3 ms, nu dt / h^2 = 107): backward Euler (fft) is exact at steady state at any step;
# projection_adi (Crank-Nicolson-like, not L-stable) rings for a few steps after the impulsive
# start at large nu dt / h^2 (peak 1.4 U next to the lid at 5, none at 1): give dt= to resolve
# the start-up.
duration: 0.3

scene:
  name: couette
  domain:
    kind: channel
    Lx: 600.0e-6
    H: 300.0e-6
    Nx: 128
    Nz: 64
  fluid:
    rho: 998.3
    nu: 1.004e-6
    advection: true
  lid:
    U: 1.0e-3
    times: null       # or a piecewise-constant schedule: U=null times=[0,3] values=[1e-3,0]
    values: null
    omega: null       # rad/s: with U, an oscillating ceiling U sin(omega t)
    stress: null      # Pa: instead of a speed, a stress-controlled ceiling (creep)
    stress_until: null  # s: the stress removed then (recovery)
  initial_flow: rest
