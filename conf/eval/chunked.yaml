# Plain chunked execution (mode `chunk`, no temporal ensembling): a new chunk every `chunk_steps`
# policy steps (null = the model chunk size).
defaults:
  - default
  - _self_
mode: chunk
