# Root config composed by `axionml <command>` and by `python train.py`.
# One group per swappable part (DESIGN §1); pick options with group=option, override any key.
defaults:
  - paths: default
  - physics: default          # axion/plasma delay conventions (physics.convention=paper, physics.shape=signed)
  - sensitivity: paper        # Δt_min scenarios for the (m_a, 1/f_a) sensitivity figure
  - pulsar: j1933             # PSR J1933−6211
  - observation: l_band       # 1–2 GHz, 20 tiles × 32 channels, GBT
  - noise: default            # radiometer + intrinsic red timing noise
  - simulator: analytic       # waterfall | toa | analytic
  # denoise: chosen by the simulator's own defaults list (analytic -> linear_fit, toa/waterfall ->
  # pint_gls, realgrid -> realgrid); override with denoise=<option> as usual.
  - injection: default        # injection.per=pulsar (one signal per pulsar block) | epoch (the paper's)
  - data: paper               # SNR tier set: paper (peak SNR) | matched (matched-filter SNR)
  - executor: local           # where build-data runs its blocks: local (joblib) | dask | slurm
  - model: attention_inception
  - stage: curriculum         # curriculum | pretrain | high | medium | low | extremely_low | mixed
  - datamodule: default
  - trainer: cpu              # cpu | gpu | ddp
  - logger: tensorboard        # tensorboard | csv | wandb | mlflow (both offline) | many (tensorboard + csv)
  - callbacks: default        # one file per callback in conf/callbacks/; callbacks=[default,lr_monitor] adds one
  - evaluate: default
  - realdata: default         # `axionml realdata par=... tim=...`: real TOAs -> masked curves, noise model, limits
  - experiment: null          # smoke | paper | smoke_ablation | ...
  - ablation: null            # an ablation variant (conf/ablation/), e.g. ablation=no_pretrain
  - debug: null               # fast_dev_run | overfit | limit | profiler (conf/debug/)
  - _self_

seed: 0
par: null                     # realdata: a par file, or a folder of par/tim pairs (null = PINT's B1855+09)
tim: null                     # realdata: the tim file of that par (null with a folder or the default)
