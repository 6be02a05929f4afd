# @package _global_
# The 3D channel with no bodies: start-up Couette flow, periodic in x and y, floor at z = 0 and
# the ceiling at z = H moving at U in x.  The domain is 3D because Ly and Ny are given.  The same
# channel height, fluid and lid as `couette`; a narrower spanwise width (the flow does not vary
# in y).  Steady state after a few H^2/nu = 0.09 s.
# Grid: h = 9.375 um (Nz = 32), 64 x 32 x 32 = 65536 cells.  dt = 1 ms: the fft solver's
# backward-Euler viscosity is unconditionally stable (nu dt / h^2 = 11); measured (fft) against
# the exact series, max |u - u_exact| / U = 1.5e-2 at t = 0.01 s, 4.4e-3 at 0.03 s, 2e-5 at 0.09 s
# (the O(dt) transient error dominates) and 1e-14 at 0.3 s (the linear profile is exact on the
# grid).  Advection has nothing to do in this flow (u = u(z, t), v = w = 0).
# projection_adi (Douglas-Gunn on Crank-Nicolson, not L-stable) rings after the impulsive start
# at this ratio: measured peak 1.59 U in the cell next to the lid after one step, above 1.01 U
# until t = 0.027 s, converged (steady state) by the end; keep nu dt / h^2 ~ 1 (dt ~ 90 us)
# where the first few ms matter.  About 5 s (fft) and 8 s (projection_adi) on two cores.
duration: 0.3

scene:
  name: couette3d
  domain:
    kind: channel
    Lx: 600.0e-6      # m, periodic
    Ly: 300.0e-6      # m, periodic
    H: 300.0e-6       # m, floor to ceiling
    Nx: 64
    Ny: 32
    Nz: 32            # h = 9.375 um
  fluid:
    rho: 998.3        # kg/m^3, water
    nu: 1.004e-6      # m^2/s
    advection: true
  lid:
    U: 1.0e-3         # m/s, constant
  initial_flow: rest
