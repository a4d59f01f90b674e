"""exoctl: control and simulation of upper-limb rehabilitation exoskeletons.

The real-time core is C++ (``exoctl._core``); this package loads robot models, runs the
human-exoskeleton simulation and drives the command line (``exoctl --help``).
"""

from exoctl.errors import ExoctlError, ModelError

__all__ = ["ExoctlError", "ModelError"]
__version__ = "0.1.0"
