# Attention-enhanced InceptionTime (paper §3): tsai InceptionBlockPlus backbone -> BLSTM sigmoid
# temporal attention -> GAP -> BatchNorm -> Dropout -> Linear(2); plus the autoencoder's decoder.
_target_: axionml.models.network.AttentionInceptionNet
n_filters: 32            # filters per Inception branch; features F = 4 * n_filters
depth: 6                 # Inception modules (a residual shortcut every 3)
kernel_sizes: [39, 19, 9]
bottleneck: true
residual: true
lstm_hidden: 64          # per direction of the attention BLSTM
dropout: 0.5             # paper: 0.5
decoder_hidden: 32
decoder_kernel_size: 9
