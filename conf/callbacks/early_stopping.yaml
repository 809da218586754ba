# Lightning's early stopping over the whole run.  The curriculum's stages have their own stop rules
# (stage.protocol.<stage>.stop); this ends the fit itself, e.g. for a single-stage sweep:
# callbacks=[default,early_stopping] callbacks.early_stopping.monitor=val/auroc
early_stopping:
  _target_: lightning.pytorch.callbacks.EarlyStopping
  monitor: val/loss
  mode: min
  patience: 5
  min_delta: 0.0
