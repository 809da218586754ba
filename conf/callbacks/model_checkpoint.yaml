# <run dir>/checkpoints/last.ckpt at the end of every epoch (resume a killed run from it); the
# Curriculum callback itself writes each stage's best.ckpt and stage_end.ckpt.
model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  filename: last
  monitor: null
  save_top_k: 1
  every_n_epochs: 1
  save_on_train_epoch_end: true   # after the curriculum's end-of-epoch decisions
  enable_version_counter: false
