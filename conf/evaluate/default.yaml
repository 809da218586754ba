# @package _global_
# Evaluation (`axionml evaluate ckpt=...`) and scoring (`axionml predict ckpt=... input=... output=...`).
# This file is placed at the config root so that `ckpt`, `input` and `output` are plain top-level
# overrides on the command line; everything else lives under `evaluate.`.
ckpt: null            # path to an axionml Lightning checkpoint (required by evaluate and predict)
input: null           # predict: curve-set HDF5 to score (format: axionml.data.curves)
output: null          # predict: CSV to write (index, score, decision, threshold)
sweep_dir: null       # ablation: the folder of a `train.py -m experiment=smoke_ablation` sweep (one run per subfolder)

evaluate:
  _target_: axionml.evaluate.settings.EvaluateSettings   # validated once there; sections are its dataclasses
  threshold: null             # network decision threshold on P(signal); null = the checkpoint's operating
                              # point (calibrated on validation noise for stage.target_fpr); Table 1 also
                              # reports the fixed 0.5 (labelled `network @ 0.5`)
  bound_only: false           # true: no ckpt; only the optimal detector and the peak search (the bound)
  output_subdir: null         # evaluate writes into ${paths.output_dir}/evaluate/<this>; null = <run>-<stage>-<ckpt stem>
  seed: ${seed}               # random stream of the fresh draws (efficiency, controls, ensembles)
  optimal:
    offsets_per_channel: 8    # bank masses per channel (sub-channel offsets of the resonance); even
    threshold: 0.0            # decide "signal" when log Λ > this (0 = minimum error for equal priors)
    fitting_factor_draws: 500 # prior draws used to report how well the bank covers the prior
  peak_search:
    target_fpr: 0.05          # threshold of max|x| set on white noise for this false-positive rate
  efficiency:
    enabled: true
    definitions: [peak, matched]
    snr_min: 0.0
    snr_max: 8.0
    snr_step: 0.5
    n_signal_per_point: 200   # signal curves per SNR value (fresh analytic draws)
    n_null: 2000              # shared noise curves that set each detector's FPR threshold
    fprs: [0.05, 0.01]
  negative_control:
    enabled: true
    n_curves: 2000            # label-0 test curves used (all of them if fewer)
    extra_noise_sigma: 3.0    # extra Gaussian noise, in units of the per-channel sigma
    ambiguous_band: [0.25, 0.75]
    ambiguous_min_fraction: 0.5       # >= this share of scores in the band -> "inconclusive"
    null_max_positive_fraction: 0.10  # more positives than this (but no detection) -> "inconclusive"
  ensemble:
    enabled: true
    min_positive_fraction: 0.95   # detection only if MORE than this share of epochs is positive
    min_epochs: 1000              # and there are at least this many epochs
    n_epochs: 1000                # simulated ensemble size (null and signal)
    signal_snr: null              # SNR of the simulated pulsar's signal; null = top of the highest tier
    target_false_alarm: 1.0e-3    # report the per-epoch FPR the rule tolerates for this false-alarm probability
  predict:
    threshold: ${evaluate.threshold}
