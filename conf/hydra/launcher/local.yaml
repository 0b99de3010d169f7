# Local multirun on one machine: `python train.py -m hydra/launcher=local model=act,iace_split seed=0,1`.
# The joblib launcher (hydra-joblib-launcher) with one process per job; keep n_jobs * threads <= cores.
defaults:
  - joblib

n_jobs: 2
backend: loky
prefer: processes
