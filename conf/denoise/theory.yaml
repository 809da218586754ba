# Noise-free theory subtraction, no timing fit (axionml.denoise.theory.TheorySubtraction):
# residual = delay − K·DM/ν², nothing of a signal absorbed.  K must be the simulator's:
# physical (analytic/toa levels) | pint (waterfall).  The analytic level's default is linear_fit.
_target_: axionml.denoise.theory.TheorySubtraction
dispersion_constant: auto      # auto (block.truth) | physical (analytic level) | pint (waterfall)
use_block_dm: true
