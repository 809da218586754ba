# MLflow, to a local file store (offline: no tracking server); needs `pip install mlflow`.
_target_: lightning.pytorch.loggers.MLFlowLogger
experiment_name: axionml
tracking_uri: file:${paths.output_dir}/mlruns
