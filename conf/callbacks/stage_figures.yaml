# TensorBoard figures at each stage's end: score histograms, ROC, PR curve; autoencoder reconstructions.
stage_figures:
  _target_: axionml.training.stage_figures.StageFigures
