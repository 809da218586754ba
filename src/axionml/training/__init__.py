"""Training: the Lightning module, the K-Means read-out of the autoencoder and the curriculum.

Import the submodules directly (``axionml.training.module``, ``.curriculum``, ``.clustering``);
this package imports nothing heavy by itself.
"""
