# `python record.py task=<name> [key=value ...]`: scripted demonstrations -> 50 Hz ALOHA HDF5 episodes.
# `task=<name>` picks conf/task/<name>.yaml (the same group train.py uses); its `name` is the sim task.
# The other keys are the fields of act_iace.recording.RecordConfig.
defaults:
  - schema/task
  - task: transfer_cube
  - override hydra/job_logging: stdout  # no record.log in the working directory
  - _self_

num_episodes: 50
out_dir: ${task.dataset_dir}
render_size: [480, 640]  # (H, W) the frames are rendered and recorded at (task.image_size: what a policy sees)
cameras: ${task.cameras}
compress: true           # JPEG rows (ALOHA 2 layout)
jpeg_quality: 90
workers: 2
seed_start: 0
demo_noise: 0.5          # 0 = deterministic demonstrations
max_retries: 3           # a failed demo retries with seed + k * num_episodes, then is kept with success=False
episode_len: null        # null: the task's own

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
