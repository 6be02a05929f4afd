# @package _global_
# The benchmark of issue 4, the same work the IB2d peer was timed on: the conceptual scene on a
# 256 x 128 grid over 600 um x 300 um (h = 2.34 um) with ~920 particles and ~4650 links.
# d0 = 5 um is 2.1 grid cells here, inside the warning zone for leaks; it is kept to match
# the peer's network.
defaults:
  - override /scene: conceptual
  - override /observers: [metrics, detachment, snapshots, checkpoint, progress]  # no figure

duration: 0.25
dt: 2.5e-4
scene:
  domain:
    Nx: 256
    Nz: 128
