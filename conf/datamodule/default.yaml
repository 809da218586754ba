# The data module of a training run: every curve set the stages use (built or reused from the cache),
# one active at a time; the Curriculum callback switches it at stage boundaries.
# cfg, sets, grid, seed and readout size are filled in by axionml.training.run.
_target_: axionml.data.datamodule.CurveDataModule
batch_size: 64
num_workers: 0
pin_memory: null    # page-locked batches for GPU copies; null = when CUDA is available
val_fraction: 0.2   # used only if a set carries no train/validation split
