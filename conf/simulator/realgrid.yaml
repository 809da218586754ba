# Fidelity level `realgrid` (axionml.simulate.realgrid): curves on ONE REAL data set's channel grid,
# simulated from the noise-model file `axionml realdata` writes for it (<PSR>_<backend>.noise.json):
# every simulated epoch borrows a real epoch's mask and binned sigma, gets Student-t noise with the
# fitted EFAC/EQUAD scale and tails, plus the injected axion delay, and goes through the same
# per-epoch nuisance projection (denoise=realgrid) as the real curves.  The observation grid must be
# the file's grid (experiment=realdata sets it for B1855+09's L-wide_PUPPI; `axionml realdata-train`
# derives it from the file for any par/tim).
defaults:
  - /denoise@_global_.denoise: realgrid
_target_: axionml.simulate.realgrid.RealGridSimulator
noise_model: ${paths.data_dir}/real/B1855+09_L-wide_PUPPI.noise.json
observation: ${observation}
pulsar: ${pulsar}
