"""``make demo``: the main job on a small built-in default.

Runs, in order, each as its own command so that every step is something a user can repeat:

1. the physics figures (``axionml figure peak``, ``axionml figure sensitivity``);

and prints where everything was written.
"""

from __future__ import annotations

import sys

from axionml import cli

#: The steps of the demo: ``axionml`` command lines.
STEPS: list[list[str]] = [
    ["figure", "peak"],
    ["figure", "sensitivity"],
]


def main() -> int:
    """Run every step; stop at the first failure with its exit status."""
    for step in STEPS:
        print(f"\n=== axionml {' '.join(step)}", flush=True)
        status = cli.main(step)
        if status != 0:
            return status
    return 0


if __name__ == "__main__":
    sys.exit(main())
