"""``trainer.compile=true``: ``torch.compile`` the network in place when training starts."""

from __future__ import annotations

import lightning as L
from lightning.pytorch.callbacks import Callback

#: ``torch.compile`` modes accepted by ``trainer.compile_mode`` (``None`` = torch's default).
COMPILE_MODES = (None, "default", "reduce-overhead", "max-autotune", "max-autotune-no-cudagraphs")


class CompileNetwork(Callback):
    """Compile ``pl_module.net`` with ``nn.Module.compile`` (once, at ``setup``).

    ``nn.Module.compile`` compiles the module's ``__call__`` in place, without a wrapper, so
    parameter names, ``state_dict`` and checkpoints stay those of the eager network.  The first
    step of each input shape pays the compilation (tens of seconds on a GPU); it pays back over
    the thousands of steps of a curriculum, not in a smoke run.

    Parameters
    ----------
    mode
        ``torch.compile``'s mode, one of :data:`COMPILE_MODES`.
    """

    def __init__(self, mode: str | None = None):
        super().__init__()
        self.mode = mode

    def setup(self, trainer: L.Trainer, pl_module: L.LightningModule, stage: str) -> None:
        net = getattr(pl_module, "net", None)
        if net is not None and not getattr(net, "_axionml_compiled", False):
            net.compile(mode=self.mode)
            net._axionml_compiled = True
