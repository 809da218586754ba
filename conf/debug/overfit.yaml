# @package _global_
# Train every stage on the same few batches (Lightning's overfit_batches): the loss must go to ~0.
trainer:
  overfit_batches: 3
