"""Gain design (seed 000 Sec. III-IV, seed 003 Remark 4.2): admittance tuning from the human
impedance, its identification, Theorem 1's certified task-space PID gains, the sliding-mode
tuning guide, and the gains TOML files scenarios and controllers read.

Submodules: :mod:`admittance`, :mod:`identify`, :mod:`theorem1`, :mod:`sliding_mode`,
:mod:`gains`.
"""

from exoctl.design import admittance, gains, identify, sliding_mode, theorem1

__all__ = ["admittance", "gains", "identify", "sliding_mode", "theorem1"]
