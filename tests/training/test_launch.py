"""The allocator setting of CPU training: re-executed into the environment before the interpreter allocates."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from axionml.launch import ALLOCATOR_TUNABLES

SCRIPT = ("import os, sys\n"
          "from axionml.launch import reexec_with_allocator\n"
          "print('start', flush=True)\n"
          "reexec_with_allocator(__file__)\n"
          "print(os.environ.get('GLIBC_TUNABLES'), sys.argv[1:])\n")


def _run(tmp_path, **env):
    script = tmp_path / "launch_probe.py"
    script.write_text(SCRIPT)
    base = {k: v for k, v in os.environ.items() if k not in ("GLIBC_TUNABLES", "AXIONML_ALLOCATOR")}
    done = subprocess.run([sys.executable, str(script), "a=1", "b=2"], env={**base, **env}, capture_output=True,
                          text=True, timeout=60, check=True)
    return done.stdout.splitlines()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc tunables are Linux-only")
def test_the_command_runs_again_once_with_the_allocator_setting(tmp_path):
    lines = _run(tmp_path)
    assert lines == ["start", "start", f"{ALLOCATOR_TUNABLES} ['a=1', 'b=2']"]   # re-executed once, same arguments


def test_a_setting_of_the_user_or_the_opt_out_is_left_alone(tmp_path):
    assert _run(tmp_path, GLIBC_TUNABLES="glibc.malloc.tcache_count=0") == \
        ["start", "glibc.malloc.tcache_count=0 ['a=1', 'b=2']"]
    assert _run(tmp_path, AXIONML_ALLOCATOR="default") == ["start", "None ['a=1', 'b=2']"]


def test_a_runner_that_runs_the_script_in_its_own_process_is_not_replaced(tmp_path):
    script = tmp_path / "launch_probe.py"
    script.write_text(SCRIPT)
    runner = tmp_path / "runner.py"   # like runpy.run_path(train.py) inside pytest: never exec the runner
    runner.write_text(f"import runpy\nrunpy.run_path({str(script)!r}, run_name='__main__')\n")
    base = {k: v for k, v in os.environ.items() if k not in ("GLIBC_TUNABLES", "AXIONML_ALLOCATOR")}
    done = subprocess.run([sys.executable, str(runner)], env=base, capture_output=True, text=True, timeout=60,
                          check=True)
    assert done.stdout.splitlines() == ["start", "None []"]
