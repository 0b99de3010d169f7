# `python record.py task=<name> [key=value ...]`: scripted demonstrations -> 50 Hz ALOHA HDF5 episodes.
# `task=<name>` picks conf/task/<name>.yaml (the same group train.py uses); its `name` is the sim task.
# The other keys are the fields of act_iace.recording.RecordConfig, with its defaults (`record_schema`,
# act_iace.recording.register_record_schema; `python record.py --cfg job` shows them all): 50 episodes,
# frames rendered and recorded at render_size 480x640 ((H, W); task.image_size is what a policy sees),
# JPEG rows (ALOHA 2 layout) at quality 90, 2 workers, seeds from 0, demo_noise 0.5 (0: deterministic
# demonstrations), a failed demo retried max_retries=3 times with seed + k * num_episodes, then kept with
# success=False, the task's own episode length. Below: only what differs.
defaults:
  - record_schema
  - schema/task
  - task: transfer_cube
  - override hydra/job_logging: stdout  # no record.log in the working directory
  - _self_

out_dir: ${task.dataset_dir}
cameras: ${task.cameras}

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
