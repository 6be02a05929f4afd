# @package _global_
# Figure 4 of Alpkvist & Klapper: a mushroom-shaped colony, carved from two binary images
# (configs/shapes/mushroom_front.png and _side.png, made by studies/paper/make_mushroom_images.py:
# a stem 60 um wide with a small cavity near its base, a cap 200 um x 170 um rising to 230 um),
# and a smaller colony downstream, both attached to the floor of a 3D channel sheared by its
# ceiling at 1 mm/s.  The paper: deforming by 3.27 s, compressed along x at 4.07 s, fully
# detached at 5.67 s and tumbling onto the small colony, which then detaches too.
# studies/paper/README.md reports what this scene does and how its stiffness was chosen.
duration: 6.0
# dt is part of the calibration of G below (the detachment time depends on it: at 5e-4 s the
# mushroom does not detach by 6 s); dt=auto runs stable too (studies/stability/auto_scenes.md)
dt: 1.0e-3

spring:
  G: 1.06804183       # Pa, calibrated (the network constant below): the links of the nominal
                      # 0.87 Pa the scene was first tuned with (seed 0 detaches at 5.54 s;
                      # studies/paper/calibrate_mushroom.py).  Over seeds the median detachment
                      # time is the paper's 5.67 s at 1.096 Pa [1.016, 1.182] on this lattice,
                      # 0.948 Pa on a converged one (its body 1.156 times as stiff):
                      # studies/detachment/README.md

observers:
  snapshots:          # the paper's panels, the force density for Figure 4f, float32 fields
    times: [3.27, 4.07, 5.67]
    force: true
    precision: single

scene:
  name: mushroom
  domain:
    kind: channel
    Lx: 600.0e-6      # m, periodic
    Ly: 300.0e-6      # m, periodic
    H: 300.0e-6       # m
    Nx: 64
    Ny: 32
    Nz: 32            # h = 9.375 um
  fluid:
    rho: 998.3
    nu: 1.004e-6
    advection: true
  lid:
    U: 1.0e-3
    times: null
    values: null
    omega: null       # rad/s: with U, an oscillating ceiling U sin(omega t)
    stress: null      # Pa: instead of a speed, a stress-controlled ceiling (creep)
    stress_until: null  # s: the stress removed then (recovery)
  initial_flow: rest
  network:
    d0: 8.8e-6        # m: 7173 particles, 66868 links and 1168 anchor links at seed 0
    perturbation: 0.8
    cutoff: 1.6       # 9.3 links per particle, the paper's 67816 / 7146 = 9.5
    lattice: hexagonal
    coefficient: 1.4403  # the network constant C measured for this network (3D, cutoff 1.6,
                         # perturbation 0.8, d0/h 0.94): studies/calibration/README.md
  bodies:
    mushroom:
      attached: true
      shape:
        kind: silhouette
        front: shapes/mushroom_front.png
        side: shapes/mushroom_side.png
        lower: [120.0e-6, 60.0e-6, 0.0]
        upper: [320.0e-6, 240.0e-6, 240.0e-6]
    small:
      attached: true
      shape: {kind: rectangle, lower: [380.0e-6, 120.0e-6, 0.0], upper: [440.0e-6, 180.0e-6, 50.0e-6]}
