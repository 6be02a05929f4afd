# @package _global_
# Figure 3 of Alpkvist & Klapper: a towering colony (the streamer) and two smaller colonies on
# the floor; the ceiling moves at 1 mm/s for 0 <= t < 3 s and stops.  The streamer bends while
# the flow drives it, storing elastic energy, and pushes back toward its initial position once
# the flow stops.  The tip observer records its tip displacement and elastic energy.  Breakage
# is off: this is the paper's elastic recoil (studies/paper/README.md reports the stiffness and
# what it does).  The paper's figure times are 0.28, 1.48, 2.98 and 15 s.
defaults:
  - override /breakage: none
  - override /observers: [metrics, detachment, tip, snapshots, checkpoint, progress, figure]

duration: 15.0
dt: 5.0e-4

spring:
  G: 0.05             # Pa: soft enough to be stretched across the domain by 2.98 s

observers:
  snapshots:
    times: [0.28, 1.48, 2.98, 15.0]

scene:
  name: streamer
  domain:
    kind: channel
    Lx: 600.0e-6      # m, periodic
    H: 300.0e-6       # m
    Nx: 128
    Nz: 64            # h = 4.6875 um
  fluid:
    rho: 998.3
    nu: 1.004e-6
    advection: true
  lid:
    U: null
    times: [0.0, 3.0]
    values: [1.0e-3, 0.0]  # m/s: moving until t = 3 s, then at rest
  initial_flow: rest
  network:
    d0: 5.0e-6
    perturbation: 0.8
    cutoff: 1.8
    lattice: hexagonal
  bodies:
    streamer:
      attached: true
      shape: {kind: rectangle, lower: [130.0e-6, 0.0], upper: [170.0e-6, 200.0e-6]}
    left:
      attached: true
      shape: {kind: rectangle, lower: [300.0e-6, 0.0], upper: [350.0e-6, 40.0e-6]}
    right:
      attached: true
      shape: {kind: rectangle, lower: [430.0e-6, 0.0], upper: [470.0e-6, 60.0e-6]}
