# Top-level config: `python train.py model=<name> task=<name> train=<profile> [key=value ...]`.
# One name is the YAML file, the registry key and the run-directory tag (CONTRIBUTING.md §3).
defaults:
  - schema/model   # the dataclass schemas (act_iace.config.register_configs): YAMLs hold only differences
  - schema/task
  - schema/train
  - schema/eval
  - model: act          # the architecture (conf/model/<name>.yaml)
  - model_size: cpu     # its size (conf/model_size/); train=paper and train=smoke pick their own
  - task: transfer_cube
  - train: cpu
  - eval: default
  - _self_

seed: 0
# Path of an existing run directory to continue from its checkpoints/last (its saved config.yaml wins).
resume: null

hydra:
  output_subdir: ${rank_output_subdir:}   # .hydra/ in rank 0 only under torchrun
  run:
    # A resumed run keeps writing into its own directory.
    dir: ${first_set:${resume},outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${model.name}_${task.name}_s${seed}}
  sweep:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_multirun
    subdir: ${model.name}_${task.name}_s${seed}
  job:
    chdir: false
