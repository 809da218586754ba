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

import sys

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
    """Hydra's task: check the whole config, train; any failure is one line and a non-zero exit."""
    from hydra.core.hydra_config import HydraConfig

    from axionml.guard import run_guarded
    from axionml.logs import print_each_line_once
    from axionml.training.preflight import check_train_config, resumed_run_dir, tidy_run_dir

    print_each_line_once()  # Lightning prints its own lines; Hydra's train.log still gets every line

    def work() -> float:
        check_train_config(cfg)   # trainer, callbacks, folders: before any curve set is built
        return train(cfg)

    status, metric = run_guarded("train.py", work)
    tidy_run_dir(HydraConfig.get().runtime.output_dir, resumed_run_dir(cfg.get("ckpt_path")))
    if status:
        raise SystemExit(status)
    return metric


def cli(argv: list[str] | None = None) -> int:
    """``python train.py [overrides]``: check the overrides on one line, then run Hydra; the exit status.

    Missing config options and unknown keys are reported as ``train.py: error: <key>: ...`` with exit
    status 2 instead of Hydra's several lines; ``AXIONML_DEBUG=1`` shows tracebacks; SIGTERM (also
    while Hydra sets up) exits with 143 after the work has unwound.
    """
    from axionml.guard import EXIT_TERMINATED, Terminated, run_guarded, terminate_on_sigterm
    from axionml.io.hydra_outputs import guard_hydra_writes
    from axionml.training.preflight import check_train_argv

    argv = list(sys.argv[1:] if argv is None else argv)
    with terminate_on_sigterm():
        status, _ = run_guarded("train.py", lambda: check_train_argv(argv))
        if status:
            return status
        sys.argv = [sys.argv[0], *argv]
        guard_hydra_writes()   # Hydra's .hydra/*.yaml atomic, its failures one line (axionml.io.hydra_outputs)
        try:
            main()
        except Terminated:
            print("train.py: error: terminated (SIGTERM)", file=sys.stderr, flush=True)
            return EXIT_TERMINATED
        except SystemExit as err:
            return err.code if isinstance(err.code, int) else (0 if err.code is None else 1)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
