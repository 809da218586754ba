# The network's layer table at the start of the fit: callbacks=[default,model_summary].
model_summary:
  _target_: lightning.pytorch.callbacks.RichModelSummary
  max_depth: 2
