# ACT (Zhao et al. 2023): one encoder over [z, qpos, all camera tokens], one decoder, 14-d chunk.
# Only what differs from act_iace.models.config.ModelConfig (the schema; `train.py --cfg job` shows all).
name: act
