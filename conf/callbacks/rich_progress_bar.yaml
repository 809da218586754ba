# Rich's progress bar on a terminal: callbacks=[default,rich_progress_bar].
rich_progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
