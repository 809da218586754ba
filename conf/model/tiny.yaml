# A small attention-InceptionTime for the smoke experiment and the tests (seconds per epoch on a CPU).
_target_: axionml.models.network.AttentionInceptionNet
n_filters: 8
depth: 3
kernel_sizes: [19, 9, 5]
bottleneck: true
residual: true
lstm_hidden: 16
dropout: 0.5
decoder_hidden: 16
decoder_kernel_size: 5
