"""Train the attention-InceptionTime through the paper's curriculum: ``python train.py [overrides]``.

The top-level entry point of a checkout; the same as ``axionml train [overrides]`` (the installed
command), whose module :mod:`axionml.commands.train` holds the code and the examples.
"""

import sys

from axionml.commands.train import cli, main, train  # noqa: F401 - main/train for tests and `import train`

if __name__ == "__main__":
    from axionml.launch import reexec_with_allocator

    # CPU training's allocator setting (docs/performance.md); AXIONML_ALLOCATOR=default: off
    reexec_with_allocator(__file__)
    sys.exit(cli())
