# Noise-free theory subtraction for the analytic level (axionml.denoise.theory.TheorySubtraction):
# residual = delay − K·DM/ν².  K must be the simulator's: physical (analytic level) | pint (waterfall).
_target_: axionml.denoise.theory.TheorySubtraction
dispersion_constant: auto      # auto (block.truth) | physical (analytic level) | pint (waterfall)
ref_freq_hz: 1.0e9
use_block_dm: true
