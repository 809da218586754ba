# @package _global_
# One training and one validation batch of the first stage, then stop: a run's plumbing in seconds.
# No checkpoints or logs are written (Lightning's fast_dev_run); the run ends with exit status 0.
trainer:
  fast_dev_run: true
