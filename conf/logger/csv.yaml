# CSV files in <run dir>/csv/metrics.csv (save_dir filled in by axionml.training.run).
_target_: lightning.pytorch.loggers.CSVLogger
name: csv
version: ""
