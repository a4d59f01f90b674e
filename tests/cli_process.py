"""The exoctl command as a child process, the way a user runs it (shared by the CLI tests)."""

import subprocess
import sys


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
