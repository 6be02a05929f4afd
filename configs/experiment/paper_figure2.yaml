# @package _global_
# The conceptual example as long as the paper ran it (Figure 2 panels at 0.0672, 2.87, 8.87 and
# 11.6 s, landed on exactly), and snapshots every 0.1 s for a movie.  About 46 400 steps: a few
# minutes on two cores (studies/paper/README.md).
defaults:
  - override /scene: conceptual

duration: 11.6
dt: 2.5e-4          # s: the step of the figure and numbers in studies/paper
observers:
  snapshots:
    interval: 0.1
    times: [0.0672, 2.87, 8.87, 11.6]
