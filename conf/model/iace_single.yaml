# Per-arm local encoders + IACE; one decoder over [left, right, IACE] memory (paper Fig. 1a).
# Only what differs from act_iace.models.config.ModelConfig (the schema; `train.py --cfg job` shows all).
name: iace_single
