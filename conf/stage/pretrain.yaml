# @package _global_
# Train only the `pretrain` stage of the protocol (conf/stage/protocol.yaml).
defaults:
  - protocol
  - _self_
init_ckpt: null      # pre-training starts from random weights
stage:
  name: pretrain
  run: [pretrain]
