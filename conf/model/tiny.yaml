# A small attention-InceptionTime for the smoke experiment and the tests (seconds per epoch on a CPU).
_target_: axionml.models.spec.NetworkSpec
n_filters: 8
depth: 3
kernel_sizes: [19, 9, 5]
bottleneck: true
residual: true
lstm_hidden: 16
dropout: 0.5
latent_dim: 8            # the autoencoder's bottleneck (100 channels -> 8 numbers)
latent_pool: 8
decoder_hidden: 64
