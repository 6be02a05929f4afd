# @package _global_
# The conceptual example as long as the paper ran it (Figure 2 panels at 0.0672, 2.87, 8.87 and
# 11.6 s), with snapshots every 0.1 s.  About 46 400 steps: several minutes on two cores.
defaults:
  - override /scene: conceptual

duration: 11.6
observers:
  snapshots:
    interval: 0.1
