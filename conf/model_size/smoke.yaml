# @package model
# Seconds, for tests and CI (`train=smoke` selects it): a tiny transformer; the backbone is ModelConfig's.
hidden_dim: 32
dim_feedforward: 64
nheads: 2
enc_layers: 1
local_enc_layers: 1
iace_layers: 1
chunk_size: 8
latent_dim: 8
