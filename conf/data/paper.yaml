# The paper's SNR tiers on the *peak* SNR max_k |s_k|/σ_k (DESIGN §4, paper Table 1).
# Sets: pretrain (noise / noiseless-signal pairs), one per tier, test (equal share of every tier).
# Built and cached by axionml.data.build.ensure_curve_set; `axionml build-data data.which=high`.
_target_: axionml.data.tiers.CurveSetSpec
snr_definition: peak          # peak | matched
tiers:                        # name: [low, high) — ordered; the `tier` field indexes this order
  high: [1.5, 2.0]
  medium: [1.0, 1.5]
  low: [0.5, 1.0]
  extremely_low: [0.1, 0.5]
# Each key bounds one kind of set, and only that one: a small build sets all three, e.g.
#   data.n_per_tier=40 data.n_test_per_tier=8 data.n_pretrain_pairs=20 (docs/performance.md)
n_per_tier: 10000             # curves per TIER set (not pretrain/test), half with a signal; 80/20 train/val via `split`
n_test_per_tier: 2000         # curves of each tier in the test set (the test set holds tiers x this)
n_pretrain_pairs: 1000        # the paper's 1,000 pure-noise / noiseless-signal pairs (2 curves each)
pretrain_snr: null            # [low, high] SNR of the noiseless signals; null = span of all tiers
val_fraction: 0.2             # share of each label in validation (split = 1)
edge_margin_channels: 2.0     # resonance kept this many channels inside the band edges
epochs_per_block: ${observation.epochs_per_block}   # epochs simulated + denoised together
n_workers: null               # worker processes; null = up to all local cores, as many as the work pays for (never changes the arrays)
which: all                    # set written by `axionml build-data`: pretrain | <tier> | test | all
