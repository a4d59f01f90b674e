"""Headless Chromium (Debian's, installed by `make system-deps`) for the tests that render pages:
no network, a profile of its own, a fixed window."""

import subprocess

WINDOW = (1280, 900)


def chromium(profile, *args, timeout=120):
    """Run chromium --headless with `args` (e.g. --dump-dom URL); `profile` is a folder it owns."""
    return subprocess.run(
        [
            "chromium",
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
