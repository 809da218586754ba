# Weights & Biases, offline (files under <run dir>/wandb; `wandb sync` uploads them).  Needs
# `pip install wandb`.
_target_: lightning.pytorch.loggers.WandbLogger
project: axionml
offline: true
log_model: false
