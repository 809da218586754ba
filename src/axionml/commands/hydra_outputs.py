"""Hydra's own writes in ``python train.py``: atomic, and any failure one line with exit status 2.

Before the task runs, Hydra's ``run_job`` sets up the job's log file (``hydra.job_logging``) and writes
``.hydra/{config,hydra,overrides}.yaml`` with a plain ``open(..., "w")``: on a full disk that leaves a
truncated ``hydra.yaml`` under its final name and ends in Hydra's traceback; a bad ``hydra.job_logging.*``
override ends in a 23–29-line traceback of :func:`logging.config.dictConfig`.  Both happen outside the
task, so :func:`axionml.guard.run_guarded` never sees them.  :func:`guard_hydra_writes` (called once by
``train.py`` before Hydra starts) replaces the two functions of ``hydra.core.utils`` that do this:

* ``_save_config`` writes through :func:`axionml.io.atomic.write_text_atomic` (the old file or the new
  one, never a part), and a failure is one line naming the file;
* ``configure_log`` turns a failure into one line naming ``hydra.job_logging``.

After such a failure the run folder is removed when it holds nothing but Hydra's own files
(:func:`axionml.training.preflight.tidy_run_dir`), and the process exits with status 2.  The job's
log file on a full disk is not allowed to print a traceback per record (``logging.raiseExceptions``
is off): the outputs' own writes report the full disk.
"""

from __future__ import annotations

import logging
from pathlib import Path

_PROG = ["train.py"]   # the program name of the one-line errors (``train.py`` or ``axionml train``)


def _fail(err: BaseException, run_dir: Path | None) -> None:
    from axionml.guard import report_failure
    from axionml.training.preflight import tidy_run_dir

    status = report_failure(_PROG[0], err)
    if run_dir is not None:
        tidy_run_dir(run_dir)
    raise SystemExit(2 if status == 1 else status)


def guard_hydra_writes(prog: str = "train.py") -> None:
    """Install the atomic, one-line versions of Hydra's config writer and log set-up (module docstring)."""
    import hydra.core.utils as hydra_utils

    _PROG[0] = prog
    if getattr(hydra_utils._save_config, "_axionml", False):
        return
    original_configure_log = hydra_utils.configure_log

    def save_config(cfg, filename: str, output_dir: Path) -> None:
        from omegaconf import OmegaConf

        from axionml.io.atomic import write_text_atomic

        output_dir = Path(output_dir)
        try:
            write_text_atomic(output_dir / filename, OmegaConf.to_yaml(cfg), fsync=False)
        except Exception as err:  # a full disk, a read-only folder: one line, no partial file
            _fail(err, output_dir.parent)

    def configure_log(log_config, verbose_config=False) -> None:
        try:
            original_configure_log(log_config, verbose_config)
        except Exception as err:  # dictConfig raises ValueError/TypeError/AttributeError
            from axionml.exceptions import ConfigError

            inner = err.__cause__ or err
            _fail(ConfigError("hydra.job_logging", f"cannot set up the job's logging ({type(inner).__name__}: "
                              f"{str(inner).strip().splitlines()[0][:160] if str(inner).strip() else ''})",
                              "a logging.config.dictConfig mapping (hydra/job_logging=default, none, ...)"), None)

    save_config._axionml = True
    hydra_utils._save_config = save_config
    hydra_utils.configure_log = configure_log
    logging.raiseExceptions = False
