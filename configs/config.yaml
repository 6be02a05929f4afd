# The top config: the paper's choices.  Scenes set duration and dt; the command line wins.
defaults:
  - _self_
  - solver: fft
  - kernel: peskin4
  - spring: hookean
  - breakage: strain
  - scene: conceptual
  - experiment: null

duration: 1.0     # s of simulated time
dt: 2.0e-4        # s
seed: 0           # network perturbation and anything else random
resume: false     # continue a killed run from the checkpoint in its run folder (hydra.run.dir)

output:
  snapshot_interval: 0.0   # s of simulated time between snapshots; 0 for none
  metrics_interval: 0.0    # s between time-series samples; 0 for about 200 samples per run
  checkpoint_interval: 0.0 # s of simulated time between checkpoints; 0 for none on this schedule
  checkpoint_wall_interval: 600.0  # s of wall-clock time between checkpoints; 0 for none
  figure: true             # write figure.png of the final state
  progress: true           # progress bar (switches itself off without a terminal)

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
  job:
    name: biofilm-ib
    chdir: false
  help:
    app_name: biofilm-ib
