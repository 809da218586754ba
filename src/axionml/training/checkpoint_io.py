"""Lightning checkpoints written with :mod:`axionml.io.atomic`: a killed run never leaves a partial ``.ckpt``.

Lightning's own ``TorchCheckpointIO`` writes through an fsspec transaction whose temporary file is
made by :func:`tempfile.mkstemp` in the *system* temporary folder and then moved with
:func:`shutil.move`.  When that folder is on another file system (a tmpfs ``/tmp``, a node-local
disk) the move is a copy into the final name — not atomic — and a kill leaves the temporary copy
behind in ``/tmp``.  :class:`AtomicCheckpointIO` writes next to the target under a unique name and
renames it (same file system), and removes the orphans of killed writers in the checkpoint folder.
The checkpoint is serialised in memory first, so that a full disk fails in a plain ``write`` (reported
as one line naming the file by :func:`~axionml.io.atomic.atomic_path`).
"""

from __future__ import annotations

from typing import Any

import torch
from lightning.fabric.plugins.io.torch_io import TorchCheckpointIO

from axionml.io.atomic import atomic_path


class AtomicCheckpointIO(TorchCheckpointIO):
    """``TorchCheckpointIO`` whose :meth:`save_checkpoint` is atomic on local paths."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path, storage_options: Any | None = None) -> None:
        """``torch.save(checkpoint)`` to a unique temporary file beside ``path``, then rename onto ``path``."""
        if storage_options is not None:
            raise TypeError(f"{type(self).__name__} takes no storage_options")
        import io

        buffer = io.BytesIO()   # serialised in memory: a full disk is then a plain ENOSPC on the write below,
        torch.save(checkpoint, buffer)   # one line naming the file, not torch's "unexpected pos" from its zip writer
        with atomic_path(path) as tmp, open(tmp, "wb") as handle:
            handle.write(buffer.getbuffer())
