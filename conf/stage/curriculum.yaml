# @package _global_
# The whole protocol of conf/stage/protocol.yaml in one Trainer.fit: pretrain -> high -> medium -> low
# -> extremely_low.  A killed run resumes with ckpt_path=<run dir>/checkpoints/last.ckpt.
defaults:
  - protocol
  - _self_
init_ckpt: null      # optional: weights to start the first stage from
stage:
  name: curriculum
