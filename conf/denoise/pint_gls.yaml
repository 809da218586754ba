# PINT red-noise GLS fit and subtraction (axionml.denoise.pint_gls.PintGlsDenoiser).
# Offline by default: barycentric TOAs ("@"), builtin astropy ephemeris, no clock files, no BIPM.
_target_: axionml.denoise.pint_gls.PintGlsDenoiser
fit_params: [F0, DM]               # fitted besides the offset; any of F0 F1 DM RAJ DECJ
dmx: false                         # one DM offset per epoch (DMX_i); replaces DM (then fit_params=[F0])
fd_terms: 0                        # profile-evolution terms FD1..FDn
fit_noise: true                    # fit TNREDAMP/TNREDGAM inside [-20, -8] x [0, 8] (else keep the values below)
red_noise_log10_amplitude: -13.0   # TNREDAMP start (or fixed) value
red_noise_spectral_index: 3.0      # TNREDGAM start (or fixed) value
red_noise_n_harmonics: 30          # TNREDC
max_iterations: 10                 # downhill steps per timing fit
noise_fit_iterations: 2            # timing-fit / noise-fit alternations
noise_uncertainties: false         # Hessian uncertainties of the noise parameters (slower)
fast_path: false                   # the fit as a linear GLS operator + per-block hyperparameter refit
fast_path_operator: structured     # structured (numpy, ms to build) | pint (PINT's design matrix, cached on disk)
observatory: "@"                   # "@" barycentre | a PINT site | a new name + observatory_itrf_xyz_m
observatory_itrf_xyz_m: null       # [x, y, z] m: register a simulation site without a clock file
ephem: builtin                     # builtin works offline; de440 etc. need ephem_path
ephem_path: null                   # local JPL .bsp kernel (file or folder)
clock_dir: null                    # local clock files (PINT_CLOCK_OVERRIDE layout), real data only
clock_file: null                   # clock file name of a registered site
include_bipm: false                # TT(BIPM) needs the BIPM file locally
par_file: null                     # use this par file instead of the generated one
