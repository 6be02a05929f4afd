# @package _global_
# A small sweep: the conceptual scene with both kernels and two shear moduli, 0.5 s each.
#   biofilm-ib experiment=kernel_comparison
defaults:
  - override /scene: conceptual
  - override /observers: [metrics, detachment, snapshots, checkpoint]  # no figure

duration: 0.5

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      kernel: peskin3,peskin4
      spring.G: 0.5,1.0
