# Per-arm local encoders + IACE; left/right decoders over [own arm, IACE] (paper Fig. 1b).
# Only what differs from act_iace.models.config.ModelConfig (the schema; `train.py --cfg job` shows all).
name: iace_split
