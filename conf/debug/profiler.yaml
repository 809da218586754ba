# @package _global_
# Lightning's simple profiler: time per hook, printed at the end and written to <run dir>/fit-profile.txt.
trainer:
  profiler:
    _target_: lightning.pytorch.profilers.SimpleProfiler
    filename: profile
