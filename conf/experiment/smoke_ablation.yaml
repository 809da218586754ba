# @package _global_
# What each stage is worth, on the smoke data and seeds:  axionml train -m experiment=smoke_ablation
# (the pretrained_labels_* variants start from the full run's pre-trained weights), then
#   axionml ablation experiment=smoke sweep_dir=outputs/ablation/smoke   (one table + PNG).
# Every variant gets the same supervised budget: 400 optimiser steps (medium 8 + low 4 + extremely_low
# 4 epochs of 1,600 curves, or mixed 4 epochs of 6,400 curves); a label fraction keeps the steps per
# epoch and only reduces the distinct labelled curves.
defaults:
  - smoke              # its stage.protocol.mixed.max_epochs = 4 gives the equal budget
  - _self_

hydra:
  mode: MULTIRUN
  sweep:
    dir: ${paths.output_dir}/ablation/smoke
    subdir: ${hydra:runtime.choices.ablation}
  sweeper:
    params:
      ablation: full,no_pretrain,mixed,scratch_labels_10,scratch_labels_1,pretrained_labels_100,pretrained_labels_10,pretrained_labels_1
