# SLURM through submitit, with mbnav's defaults (docs/cluster.md):
#   python -m mbnav.run -m experiment=paper_fig3 hydra/launcher=slurm hydra.launcher.partition=cpu
# Each job of a sweep is one task of one SLURM job array; it runs `trials` closed-loop trials in
# one process on `threads` cores. Every key of hydra-submitit-launcher's submitit_slurm works here
# (qos, constraint, exclude, additional_parameters, setup, ...); override any of them on the
# command line (hydra.launcher.account=myproject) or in a copy of this file.
defaults:
  - submitit_slurm
  - _self_

partition: null          # null: the cluster's default partition
account: null            # null: the user's default account
timeout_min: 120         # per job; the paper_fig3 grid's largest job is the 32,000-KC LSH one
cpus_per_task: ${threads}   # torch threads of one job (threads=1: one core a job)
mem_gb: 2                # per job; paper_fig3's largest process peaks at about 0.7 GB
array_parallelism: 64    # jobs of the array that may run at once
max_num_timeout: 3       # a job that reaches timeout_min is requeued (3 times at most) and skips
                         # the trials it had finished; a preempted job is requeued every time
