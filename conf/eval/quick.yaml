# A few episodes in one process, for smoke tests and `make demo`.
defaults:
  - default
  - _self_
episodes: 5
workers: 1
videos: 1
