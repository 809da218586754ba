# `axionml realdata [par=FILE tim=FILE | par=FOLDER] [ckpt=MODEL] [output=FOLDER]` (axionml.realdata).
# Real TOAs -> per-epoch masked curves on one backend's channel grid -> a noise model fitted to them ->
# whitened curves, simulated nulls, detector verdicts and the 95% limit on 1/f_a in both conventions.
_target_: axionml.realdata.settings.RealDataSettings
par: ${par}
tim: ${tim}
grid:
  flag: auto                  # tim flag naming the backend; auto: enterprise's ranking -group, -g, -sys, -i,
                              # -f, else -fe_-be (axionml.realdata.backends); or one flag name (f, sys, ...)
  flag_value: auto            # every backend on its own grid from its TOAs (axionml.realdata.grids;
                              # first_centre_hz, channel_width_hz, n_chan are then derived, not read), or one
                              # backend (B1855+09: 430_ASP | 430_PUPPI | L-wide_ASP | L-wide_PUPPI) on the grid below
  first_centre_hz: 1.1495e+9  # evenly spaced grid: 1149.5 ... 1762.0 MHz (PUPPI's 12.5 MHz channels)
  channel_width_hz: 1.25e+7
  n_chan: 50
  epoch_gap_days: 0.5         # a gap of at least this starts a new epoch (PINT's TOAs.get_clusters rule)
  min_coverage: 0.8           # drop epochs with data in fewer than this share of the channels
  min_epochs: 4               # fewer usable epochs than this: an error
nuisance:
  terms: [offset, dm]         # per-epoch fit: offset (always), dm (DMX-like nu^-2), fd (log-nu powers)
  fd_order: 1
noise:
  pattern: true               # persistent per-channel offset pattern (degenerate with a static axion delay)
  floor: true                 # EFAC and EQUAD of the binned channels, maximum likelihood
  tails: true                 # Student-t tails, dof by maximum likelihood
  n_iter: 4
check:                        # keep non-white analyses out of the verdict (axionml.realdata.robust)
  outlier_sigma: 10.0         # drop epochs with a whitened channel beyond this many sigma, refit (null = off)
  max_rounds: 3
  max_var_ratio: 1.5          # whitened real variance outside [1/r, r] ...
  min_dof: 3.0                # ... or Student-t dof below this: out of the combined verdict, with the reason
limits:
  enabled: true
  per_epoch: true             # false: only the persistent (stacked) limit, which costs no simulation
  masses_per_channel: 1       # limit masses: resonances a quarter channel above each channel edge
  n_sim: 400                  # simulated epochs per efficiency point
  efficiency: 0.95            # per-epoch limit: amplitude detected in this share of epochs
  report_positions: [0.25, 0.5, 0.75]   # band positions of the three masses quoted in the summary
likelihood:                   # static signal across the pulsars of each backend grid (axionml.realdata.likelihood)
  enabled: true
  terms: [offset, dm, fd]     # per-epoch terms projected: offset, dm, fd (log-nu powers), nu4
  fd_order: 1
  pulsar_pattern: true        # a per-pulsar channel pattern beside the backend's shared one (false: shared only)
  pattern_width: profile      # pattern prior width: profile (per mass, amplitude profiled) | null (once, at a = 0)
  template_ecorr: true        # templates decorrelated for ECORR like the residuals (false: binned only)
  halo:
    profile: nfw              # nfw (rho(R_sun) = physics.rho_gev_cm3) | uniform (the paper's rho*D)
    scale_radius_kpc: 20.0
    n_steps: 2001
  n_null: 200                 # sign-flip null realisations: scatter of the significance, global p-value
  distance_draws: 400         # draws of every pulsar's distance for the distance-marginalised limit (0: off)
crossfit:                     # each epoch scored with a noise model and threshold fitted without it
  k: 4                        # folds over epochs (epoch e in fold e mod k); the verdict uses these scores
coverage:                     # static signals injected into the real TOAs, the whole pipeline rerun (costly)
  enabled: false
  amplitude_factors: [0.25, 0.5, 1.0, 2.0, 4.0]   # multiples of the quoted static 95% limit a95
  n_realisations: 20          # the real residuals + sign-flipped ones (noise realisations)
  band_positions: [0.25, 0.5, 0.75]
n_sim: 4000                   # simulated null epochs (thresholds, simulated-null FPR)
target_fpr: 0.05              # every detector's threshold is set on simulated nulls for this FPR
prior_snr: [3.0, 8.0]         # optimal detector: matched SNR prior per epoch
bank_offsets_per_channel: 4
seed: ${seed}
skip_bad_pairs: false         # folder of pairs: true lists unreadable pairs as skipped instead of stopping
distance_model: ne2001        # no >= 3 sigma parallax: ne2001 | ne2025 (mwprop, extra `ne`) | dm (DM/0.03 cm^-3, x2)
ecorr: true                   # the par's ECORR as a covariance within each binned epoch (false: ignored, as before)
n_workers: null               # processes reading pairs and analysing pulsar/backends (null = every core, 1 = here)
