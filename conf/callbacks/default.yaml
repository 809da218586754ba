# The callbacks of a training run besides the Curriculum (always first): one file per callback in
# this folder; every node with a _target_ under `callbacks` is built (axionml.training.run).
defaults:
  - model_checkpoint
  - stage_figures
  - progress_bar
  - _self_
