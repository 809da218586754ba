# The timing fit of the real-grid level (axionml.realdata.simulator.RealGridProjection): the per-epoch
# nuisance projection (offset, DM, FD terms of the noise-model file) and leverage correction that
# `axionml realdata` applies to the real epochs.  Only valid with simulator=realgrid.
_target_: axionml.realdata.simulator.RealGridProjection
noise_model: ${simulator.noise_model}
