# The training progress: on a terminal a tqdm bar described as "<stage> <k>/<max_epochs> (epoch <e>)";
# off a terminal one line every `every` batches and at each epoch's end, with the rate and the ETA.
# Built only when trainer.enable_progress_bar is true; another progress bar given later replaces it.
progress_bar:
  _target_: axionml.training.progress.stage_progress_bar
  every: 50
