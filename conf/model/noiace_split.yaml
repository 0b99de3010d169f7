# Ablation: local encoders only; left decoder over [left], right decoder over [right].
# Only what differs from act_iace.models.config.ModelConfig (the schema; `train.py --cfg job` shows all).
name: noiace_split
