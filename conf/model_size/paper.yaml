# @package model
# The paper's network, which is ACT's and ModelConfig's defaults (act_iace/models/config.py): hidden 512,
# feed-forward 3200, 8 heads, 4 encoder layers (and 4 in each arm's local encoder, 2 in the IACE), 1 decoder
# layer (the function of ACT's 7-layer stack), chunk 100, latent 32, a FrozenBatchNorm ResNet18 to layer4,
# the sequential IACE reading. `train=paper` selects it; nothing differs, so nothing is written here.
