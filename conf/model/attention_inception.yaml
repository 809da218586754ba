# Attention-enhanced InceptionTime (paper §3): tsai InceptionBlockPlus backbone -> BLSTM sigmoid
# temporal attention -> GAP -> BatchNorm -> Dropout -> Linear(2); plus the autoencoder: a pooled
# latent vector of latent_dim numbers and a decoder that rebuilds the curve from it alone.
# Builds the validated shape description; the network is made from it and the grid's channel count.
_target_: axionml.models.spec.NetworkSpec
n_filters: 32            # filters per Inception branch; features F = 4 * n_filters
depth: 6                 # Inception modules (a residual shortcut every 3)
kernel_sizes: [39, 19, 9]
bottleneck: true
residual: true
lstm_hidden: 64          # per direction of the attention BLSTM
dropout: 0.5             # paper: 0.5
latent_dim: 16           # the autoencoder's bottleneck (640 channels -> 16 numbers)
latent_pool: 16          # feature maps average-pooled into this many bins before the latent
decoder_hidden: 256      # decoder MLP width: latent -> hidden -> n_chan
