# Lightning Trainer on the CPU.  Each curriculum stage has its own max_epochs (stage.protocol.*); the keys
# below cap the whole run (a smoke test of any config: trainer.max_steps=3).  A run cut short by them
# ends with exit status 0, naming the monitors its stages did not log yet.
_target_: axionml.training.trainer.build_trainer
torch_threads: 1           # torch intra-op threads (null = one per core); see axionml/training/trainer.py
accelerator: cpu
devices: 1
precision: 32-true
log_every_n_steps: 10
num_sanity_val_steps: 0
enable_progress_bar: true
enable_model_summary: false
max_steps: null            # optimiser steps of the whole run (null = no cap)
max_epochs: null           # epochs of the whole run (null = the sum of the stages' max_epochs)
limit_train_batches: null  # fraction or number of batches per epoch (null = all; tests use a few)
limit_val_batches: null    # the same for validation (null = all)
deterministic: true         # bit-identical resume on the CPU (torch deterministic algorithms)
gradient_clip_val: null
