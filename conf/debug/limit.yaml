# @package _global_
# A few batches per epoch (every stage still runs its epochs and stop rules).
trainer:
  limit_train_batches: 3
  limit_val_batches: 2
