# @package _global_
# The detachment study's sweep (studies/detachment): the conceptual colony without the floc,
# sheared for 1.5 s, over the ceiling speed (so the wall shear stress), the network's shear
# modulus and the breakage factor: 27 runs.
#   biofilm-ib experiment=detachment_sweep hydra/launcher=joblib hydra.sweep.dir=...
defaults:
  - override /scene: conceptual
  - override /observers: [metrics, detachment, checkpoint]

duration: 1.5
dt: 2.5e-4          # s: the step of the table in studies/detachment (dt=auto varies it with G)
scene:
  bodies:
    floc: null          # the colony alone: every event is the colony's

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      scene.lid.U: 1e-3,2e-3,4e-3         # m/s: wall shear stress ~ 3.5e-3 to 1.5e-2 Pa
      spring.G: 0.1,0.3,1.0               # Pa
      breakage.factor: 1.1,1.2,1.5        # links break beyond 10, 20, 50 % strain
