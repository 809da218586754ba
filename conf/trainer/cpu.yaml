# Lightning Trainer on the CPU.  max_epochs comes from each curriculum stage (stage.protocol.*).
_target_: axionml.training.trainer.build_trainer
torch_threads: 1           # torch intra-op threads (null = one per core); see axionml/training/trainer.py
accelerator: cpu
devices: 1
precision: 32-true
log_every_n_steps: 10
num_sanity_val_steps: 0
enable_progress_bar: true
enable_model_summary: false
limit_train_batches: 1.0   # fraction or number of batches per epoch (tests use a few)
limit_val_batches: 1.0
deterministic: true         # bit-identical resume on the CPU (torch deterministic algorithms)
gradient_clip_val: null
