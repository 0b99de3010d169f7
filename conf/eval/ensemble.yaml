# The paper's (and ACT's) execution: query the policy every step and average every prediction made
# for that step, weights exp(-k * i) with i = 0 the oldest (temporal ensembling, k = 0.01 by default).
defaults:
  - default
  - _self_
mode: ensemble      # ignores the chunk_steps it inherits (the results record {"mode": "ensemble", "k": k})
