"""The exoctl command as a child process, the way a user runs it (shared by the CLI tests)."""

import ctypes
import io
import os
import signal
import subprocess
import sys
import tempfile
from contextlib import contextmanager, redirect_stderr, redirect_stdout


def exoctl(*args, timeout=600, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "exoctl.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


def exoctl_in_process(*args):
    """The same command run by `exoctl.cli.main` inside the test's process: its exit status and
    what it wrote, Python's and the C++ core's alike (captured at file descriptors 1 and 2). For
    bad input, where starting an interpreter and importing exoctl (about 1.2 CPU s) would be most of
    a test's cost; an uncaught exception still fails the test. The entry point itself (`python -m
    exoctl.cli`) is tested through `exoctl` above."""
    from exoctl.cli import main

    python_out, python_err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryFile() as fd_out, tempfile.TemporaryFile() as fd_err:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(fd_out.fileno(), 1)
        os.dup2(fd_err.fileno(), 2)
        try:
            with redirect_stdout(python_out), redirect_stderr(python_err):
                try:
                    status = main(list(args))
                except SystemExit as exit_:  # argparse's errors, --help
                    status = 0 if exit_.code is None else exit_.code
        finally:
            ctypes.CDLL(None).fflush(None)  # C stdio's buffers, before the descriptors go back
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
        fd_out.seek(0)
        fd_err.seek(0)
        stdout = python_out.getvalue() + fd_out.read().decode()
        stderr = python_err.getvalue() + fd_err.read().decode()
    assert isinstance(status, int), f"exit status {status!r}, not a number"
    return subprocess.CompletedProcess(["exoctl", *args], status, stdout, stderr)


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
