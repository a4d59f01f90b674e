"""The exoctl command as a child process, the way a user runs it (shared by the CLI tests)."""

import os
import signal
import subprocess
import sys
from contextlib import contextmanager


def exoctl(*args, timeout=600, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "exoctl.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def assert_one_line_error(result, message):
    """Bad input: exit status 2, nothing on stdout, one line on stderr that contains `message`."""
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr


@contextmanager
def device_sim(scenario, settings, *options):
    """`exoctl device sim` on 127.0.0.1, a free port; yields (url, process); always stopped."""
    command = [
        sys.executable,
        "-m",
        "exoctl.cli",
        "device",
        "sim",
        scenario,
        "--listen",
        "127.0.0.1:0",
        "--cpu",
        "0",
        *[a for s in settings for a in ("--set", s)],
        *options,
    ]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        first = process.stdout.readline()
        assert first.startswith("listening on udp://127.0.0.1:"), first + process.stderr.read()
        yield first.split()[-1], process
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
