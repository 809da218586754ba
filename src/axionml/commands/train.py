"""``axionml train [overrides]`` (also ``python train.py``): the attention-InceptionTime through the
paper's curriculum (or one stage of it), in one fit.

    axionml train experiment=smoke                       # the whole curriculum, small and fast
    axionml train stage=medium init_ckpt=outputs/<run>/checkpoints/1_high/stage_end.ckpt
    axionml train ckpt_path=outputs/<run>/checkpoints/last.ckpt     # resume a killed run
    axionml train -m experiment=smoke_ablation                        # the ablation (conf/ablation/)
    axionml train -m model.dropout=0.3,0.5 stage=medium init_ckpt=... # a sweep
    axionml train -m hydra/sweeper=optuna_medium stage=medium init_ckpt=... # Optuna sweep
    axionml train --help | --cfg job | --info                        # Hydra's own flags

This is a Hydra application (``@hydra.main`` on :func:`axionml.config.conf_dir`): outputs
(TensorBoard logs, checkpoints, curriculum.json) go to Hydra's run folder under ``outputs/``; see
:mod:`axionml.training.curriculum` for the layout.
"""

from __future__ import annotations

import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from lightning.pytorch.utilities import rank_zero_only
from omegaconf import DictConfig, OmegaConf

from axionml.config import compose_config, conf_dir
from axionml.exceptions import ConfigError
from axionml.guard import EXIT_TERMINATED, Terminated, run_guarded, terminate_on_sigterm
from axionml.io.paths import check_output_dir
from axionml.logs import print_each_line_once
from axionml.training.preflight import check_train_config, resumed_run_dir, tidy_run_dir
from axionml.training.run import run_curriculum

#: The program name of error lines: ``train.py`` (the checkout's script) or ``axionml train``.
_prog = "train.py"

#: ``python train.py`` flags that are Hydra's own business (help, config printing, other config
#: folders): with any of them the override check is left to Hydra.
_HYDRA_FLAGS_OK = ("-m", "--multirun")


def first_of_sweeps(overrides: list[str], multirun: bool = True) -> list[str]:
    """``overrides`` with every sweep (``a=1,2``, ``range(...)``, ``choice(...)``) replaced by its first value.

    Raises :class:`ConfigError` for an override Hydra's grammar cannot parse, and for a sweep when
    not ``multirun`` (Hydra refuses those without ``-m``).  Sweeps without a first value
    (``interval(...)`` of the Optuna sweeper) are dropped.
    """
    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except HydraException as err:
        text = str(err).strip().splitlines()
        raise ConfigError("overrides", text[0] if text else "cannot be parsed",
                          "key=value, group=option, +new.key=value (Hydra's override grammar)") from err
    out = []
    for override in parsed:
        if not override.is_sweep_override():
            out.append(override.input_line)
            continue
        if not multirun:
            raise ConfigError(override.get_key_element(), f"several values ({override.input_line}) without -m",
                              "one value, or python train.py -m ... for a sweep")
        try:
            first = next(iter(override.sweep_string_iterator()))
        except Exception:  # interval sweeps have no first element
            continue
        out.append(f"{override.get_key_element()}={first}")
    return out


def check_train_argv(argv: list[str]) -> None:
    """Compose ``python train.py <argv>``'s config as Hydra will, and check its run folder, before Hydra runs.

    Missing group options, unknown keys and grammar errors become one :class:`ConfigError` naming the
    key (Hydra itself prints 6–9 lines and exits with 1); ``hydra.run.dir`` (``hydra.sweep.dir`` with
    ``-m``) must be creatable.
    """
    flags = [a for a in argv if a.startswith("-")]
    if any(flag not in _HYDRA_FLAGS_OK for flag in flags):
        return
    multirun = bool(flags)
    cfg = compose_config(first_of_sweeps([a for a in argv if not a.startswith("-")], multirun),
                         return_hydra_config=True)
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    try:
        folder = OmegaConf.select(cfg, key, throw_on_resolution_failure=True)
    except Exception as err:  # an unresolvable interpolation
        raise ConfigError(key, f"cannot be resolved ({err})", "a folder path") from err
    if folder:
        check_output_dir(key, str(folder))


def train(cfg: DictConfig) -> float:
    """Run ``cfg.stage`` and return the optimised metric: the last stage's best monitored value."""
    result = run_curriculum(cfg)
    if rank_zero_only.rank != 0:  # DDP: the other ranks return the same metric, silently
        return result.metric
    if result.debug_run:
        print("debug run (trainer.fast_dev_run): one training and one validation batch ran; no checkpoint, no logs")
        return result.metric
    for name, stats in result.summary.items():
        best, last = (f"{v:.4f}" if v is not None else "not logged" for v in (stats["best"], stats["last"]))
        print(f"stage {name:>13}: {stats['epochs']:3d} epochs ({stats.get('reason')}), best {best}, last {last}")
    if result.cut_short:
        print(f"cut short by {result.cut_short} (the curriculum did not finish)"
              + (f"; not logged: {', '.join(result.unlogged)}" if result.unlogged else ""))
    point = result.operating_point
    if point is not None:
        print(f"operating threshold {point.threshold:.4g} (FPR {point.target_fpr:g} on {point.n_null} validation "
              f"noise curves)")
    board = result.run_dir / "tensorboard"
    print(f"TensorBoard logs: {board}  (tensorboard --logdir {board})")
    print(f"checkpoints:      {result.run_dir / 'checkpoints'}")
    print(f"{'last' if result.cut_short else 'final'} checkpoint: {result.final_ckpt}")
    return result.metric


@hydra.main(config_path=str(conf_dir()), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float:
    """Hydra's task: check the whole config, train; any failure is one line and a non-zero exit."""
    print_each_line_once()  # Lightning prints its own lines; Hydra's train.log still gets every line

    def work() -> float:
        check_train_config(cfg)   # trainer, callbacks, folders: before any curve set is built
        return train(cfg)

    status, metric = run_guarded(_prog, work)
    tidy_run_dir(HydraConfig.get().runtime.output_dir, resumed_run_dir(cfg.get("ckpt_path")))
    if status:
        raise SystemExit(status)
    return metric


def cli(argv: list[str] | None = None, prog: str = "train.py") -> int:
    """``python train.py [overrides]`` / ``axionml train [overrides]``: check the overrides on one line,
    then run Hydra; the exit status.

    Missing config options and unknown keys are reported as ``<prog>: error: <key>: ...`` with exit
    status 2 instead of Hydra's several lines; ``AXIONML_DEBUG=1`` shows tracebacks; SIGTERM (also
    while Hydra sets up) exits with 143 after the work has unwound.
    """
    global _prog
    _prog, before = prog, _prog
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        with terminate_on_sigterm():
            status, _ = run_guarded(prog, lambda: check_train_argv(argv))
            if status:
                return status
            sys.argv = [sys.argv[0], *argv]
            from axionml.commands.hydra_outputs import guard_hydra_writes

            guard_hydra_writes(prog)   # .hydra/*.yaml written atomically, failures one line
            try:
                main()
            except Terminated:
                print(f"{prog}: error: terminated (SIGTERM)", file=sys.stderr, flush=True)
                return EXIT_TERMINATED
            except SystemExit as err:
                return err.code if isinstance(err.code, int) else (0 if err.code is None else 1)
        return 0
    finally:
        _prog = before   # the next in-process run names itself again
