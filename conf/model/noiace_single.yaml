# Ablation: local encoders only (scene cameras join both); one decoder over [left, right].
# Only what differs from act_iace.models.config.ModelConfig (the schema; `train.py --cfg job` shows all).
name: noiace_single
