"""Build the Lightning ``Trainer`` of ``conf/trainer/*.yaml`` (the group's ``_target_``).

One setting is not a ``Trainer`` argument: ``torch_threads``, torch's intra-op thread count.
Checkpoints are written by :class:`~axionml.training.checkpoint_io.AtomicCheckpointIO` (a unique
temporary file beside the target, then a rename), so a killed run never leaves a partial ``.ckpt``.
The models here are small, so extra threads buy little, and when the cores are shared with
other processes they cost a lot: 30 Adam steps of the tiny model took 4.6 s with 1 thread and
62 s with 2 threads on a loaded 2-core machine.
"""

from __future__ import annotations

from typing import Any

from axionml.exceptions import ConfigError, require_choice, require_int


def cpu_has_bf16(cpuinfo: str = "/proc/cpuinfo") -> bool:
    """Whether the CPU computes bf16 natively (the ``avx512_bf16`` or ``amx_bf16`` flag of /proc/cpuinfo)."""
    try:
        with open(cpuinfo, encoding="utf-8") as handle:
            flags = handle.read()
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def auto_precision(accelerator: str | None) -> str:
    """``precision: auto``: ``bf16-mixed`` on a GPU and on a CPU with native bf16, ``32-true`` otherwise
    (bf16 emulated in software is slower than fp32; docs/performance.md has the measurements)."""
    if accelerator in (None, "auto"):
        import torch

        accelerator = "gpu" if torch.cuda.is_available() else "cpu"
    return "32-true" if accelerator == "cpu" and not cpu_has_bf16() else "bf16-mixed"


def build_trainer(torch_threads: int | None = None, compile: bool = False, compile_mode: str | None = None,
                  **trainer_kwargs: Any):
    """``lightning.pytorch.Trainer(**trainer_kwargs)`` after ``torch.set_num_threads(torch_threads)``.

    ``torch_threads=None`` leaves torch's default (one thread per core).  ``precision="auto"`` is
    :func:`auto_precision`; ``max_steps=None`` is no cap.  ``compile=True`` adds
    :class:`~axionml.training.compile.CompileNetwork` (``torch.compile`` of the network with
    ``compile_mode``) to the callbacks.
    """
    import lightning as L
    import torch

    from axionml.training.checkpoint_io import AtomicCheckpointIO

    if trainer_kwargs.get("precision") == "auto":
        trainer_kwargs["precision"] = auto_precision(trainer_kwargs.get("accelerator"))
    if trainer_kwargs.get("max_steps", -1) is None:   # conf/trainer: null = no cap (Lightning's -1)
        trainer_kwargs["max_steps"] = -1
    require_int("trainer.max_steps", trainer_kwargs.get("max_steps", -1), ge=-1)
    if torch_threads is not None:
        torch.set_num_threads(require_int("trainer.torch_threads", torch_threads, ge=1, allow_none=True))
    if not isinstance(compile, bool):
        raise ConfigError("trainer.compile", f"got {compile!r}", "true or false")
    if compile:
        from axionml.training.compile import COMPILE_MODES, CompileNetwork

        require_choice("trainer.compile_mode", compile_mode, COMPILE_MODES)
        trainer_kwargs["callbacks"] = [*(trainer_kwargs.get("callbacks") or []), CompileNetwork(compile_mode)]
    plugins = list(trainer_kwargs.pop("plugins", None) or [])
    plugins.append(AtomicCheckpointIO())   # checkpoints renamed into place, never half-written
    return L.Trainer(plugins=plugins, **trainer_kwargs)
