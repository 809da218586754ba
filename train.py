"""Train the attention-InceptionTime through the paper's curriculum (or one stage of it), in one fit.

    python train.py experiment=smoke                       # the whole curriculum, small and fast
    python train.py stage=medium init_ckpt=outputs/<run>/checkpoints/1_high/stage_end.ckpt
    python train.py ckpt_path=outputs/<run>/checkpoints/last.ckpt     # resume a killed run
    python train.py -m experiment=smoke_ablation                        # the ablation (conf/ablation/)
    python train.py -m model.dropout=0.3,0.5 stage=medium init_ckpt=... # a sweep
    python train.py -m hydra/sweeper=optuna_medium stage=medium init_ckpt=... # Optuna sweep

Outputs (TensorBoard logs, checkpoints, curriculum.json) go to Hydra's run folder under ``outputs/``;
see :mod:`axionml.training.curriculum` for the layout.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from axionml.config import conf_dir  # the same tree as the axionml command line ($AXIONML_CONF_DIR too)


def train(cfg: DictConfig) -> float:
    """Run ``cfg.stage`` and return the optimised metric: the last stage's best monitored value."""
    from lightning.pytorch.utilities import rank_zero_only

    from axionml.training.run import run_curriculum

    result = run_curriculum(cfg)
    if rank_zero_only.rank != 0:  # DDP: the other ranks return the same metric, silently
        return result.metric
    for name, stats in result.summary.items():
        print(f"stage {name:>13}: {stats['epochs']:3d} epochs ({stats.get('reason')}), best {stats['best']:.4f}, "
              f"last {stats['last']:.4f}")
    point = result.operating_point
    if point is not None:
        print(f"operating threshold {point.threshold:.4g} (FPR {point.target_fpr:g} on {point.n_null} validation "
              f"noise curves)")
    print(f"TensorBoard logs: {result.run_dir / 'tensorboard'}  (tensorboard --logdir {result.run_dir / 'tensorboard'})")
    print(f"checkpoints:      {result.run_dir / 'checkpoints'}")
    print(f"final checkpoint: {result.final_ckpt}")
    return result.metric


@hydra.main(config_path=str(conf_dir()), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float:
    import sys

    from hydra.errors import InstantiationException

    from axionml.config import config_error_from
    from axionml.exceptions import ConfigError
    from axionml.logs import print_each_line_once

    print_each_line_once()  # Lightning prints its own lines; Hydra's train.log still gets every line
    try:
        return train(cfg)
    except ConfigError as err:  # bad input: one line, exit status 2 (as the axionml CLI)
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    except InstantiationException as err:  # e.g. trainer.torch_threads=0: Hydra wraps our ConfigError
        print(f"error: {config_error_from(err, 'config', 'a valid _target_ config')}", file=sys.stderr)
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
