# A few episodes in one process, for smoke tests and `make demo`. A policy of train=smoke predicts chunks
# of 8: give it chunk_steps=null (whole chunks) or <= 8, or eval=ensemble; 25 is refused.
defaults:
  - default
  - _self_
episodes: 5
workers: 1
videos: 1
