# The timing fit of the real-grid level (axionml.denoise.realgrid.RealGridProjection): the per-epoch
# nuisance projection (offset, DM, FD terms of the noise-model file) and leverage correction that
# `axionml realdata` applies to the real epochs.  Only valid with simulator=realgrid.
_target_: axionml.denoise.realgrid.RealGridProjection
noise_model: ${simulator.noise_model}
