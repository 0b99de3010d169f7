# SLURM cluster multirun through submitit (hydra-submitit-launcher):
#   python train.py -m hydra/launcher=slurm hydra.launcher.partition=<p> model=act,iace_split seed=0,1,2
# One job per grid point, one GPU each. For multi-GPU DDP per job set gpus_per_node and tasks_per_node
# to the same number: the trainer picks up SLURM's ranks through submitit (act_iace/training/distributed.py).
defaults:
  - submitit_slurm

timeout_min: 1440
nodes: 1
tasks_per_node: 1
gpus_per_node: 1
cpus_per_task: 8
mem_gb: 64
partition: null
account: null
array_parallelism: 64
setup: []
