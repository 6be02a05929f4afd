# @package _global_
# The conceptual scene with a network ten times softer (G = 0.1 Pa) whose links break at 20 %
# strain (the paper's rule breaks at 100 %): pieces erode from the colony and the floc within
# the first second.  The detachment observer logs each event (time, size, mass fraction,
# centroid, velocity, erosion or sloughing, from the floor or from a free body) in result.nc.
#   biofilm-ib experiment=weak_colony
defaults:
  - override /scene: conceptual

duration: 1.5
spring:
  G: 0.1
breakage:
  factor: 1.2
