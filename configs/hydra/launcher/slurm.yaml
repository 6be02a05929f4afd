# A SLURM cluster through submitit (pip install -e ".[cluster]"): one array job per sweep.
#   biofilm-ib --multirun hydra/launcher=slurm hydra.launcher.partition=compute spring.G=0.5,1,2
# Each job gets a run folder under hydra.sweep.dir (on a filesystem the nodes share); a job the
# scheduler preempts or times out writes its checkpoint, is requeued (up to max_num_timeout
# times after time-outs) and resumes from it.  Adjust to your cluster.
defaults:
  - submitit_slurm
  - _self_

partition: null          # your cluster's partition (sinfo lists them)
timeout_min: 240         # wall-clock limit per job, minutes
cpus_per_task: 2         # the solvers use one thread by default (solver.workers)
mem_gb: 4                # per job; a 2D scene needs well under 1 GB, the 3D mushroom ~2 GB
array_parallelism: 64    # jobs running at once
max_num_timeout: 3       # requeue a timed-out job up to 3 times, resuming from its checkpoint
signal_delay_s: 120      # SLURM signals the job this long before its time limit
