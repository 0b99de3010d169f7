# @package model
# The network of the CPU profiles (`train=cpu`, the default, and `train=cpu_b16`): a smaller transformer
# (hidden 256, feed-forward 1024, 2 layers in each arm's local encoder, chunk 50: 2 s at 25 Hz) on a
# ResNet18 with GroupNorm, cut after layer3 (stride 16: a 72x96 frame is 5x6 tokens), and the parallel IACE
# reading. Everything not here is ModelConfig's (ACT's); how the network is initialised and trained (random
# init, every layer, lr 1e-4) is the profile's.
hidden_dim: 256
dim_feedforward: 1024
local_enc_layers: 2
# The IACE models' "parallel" reading (docs/architecture.md): the IACE encodes [CLS_G, qpos, scene] beside
# the local encoders. With the sequential reading (local outputs in, the model default) the IACE models
# never learned to read cam_high at this scale (docs/results.md). No-op for act and noiace_*.
iace_input: none
chunk_size: 50
backbone_norm: group_norm    # FrozenBatchNorm on a random init is the identity: an unnormalised network
backbone_stages: 3
