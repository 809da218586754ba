# @package _global_
# Train only the `extremely_low` stage of the protocol (conf/stage/protocol.yaml).
defaults:
  - protocol
  - _self_
init_ckpt: ???       # required: the checkpoint of the previous stage (…/checkpoints/<i>_<stage>/stage_end.ckpt)
stage:
  name: extremely_low
  run: [extremely_low]
