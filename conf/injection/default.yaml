# How signals are placed in a curve set (axionml.data.plan.InjectionSettings; DESIGN §9).
# per: pulsar — an axion delay belongs to the pulsar: every epoch of a block (one simulated pulsar,
#      data.epochs_per_block epochs, one timing fit) carries the same (m_a, 1/f_a) curve, or none;
#      labels, tiers and the train/validation split are per block.
# per: epoch  — the paper's setup: every curve its own label, mass and SNR; signal and noise curves
#      of one block share (and leak into) one timing fit.
# tier_snr: which SNR the data.tiers ranges bound — epoch (each epoch's curve, default) or block
#      (the whole block: sqrt(n_epochs) x the per-epoch SNR for a persistent signal).
_target_: axionml.data.plan.InjectionSettings
per: pulsar        # pulsar | epoch
tier_snr: epoch    # epoch | block
