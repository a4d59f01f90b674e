"""Safety in one place: the supervisor's configuration (SafetyConfig -> the C++ SafetySupervisor,
exoctl/safety.hpp), fault injection (FaultSpec; the kinds are the C++ FaultInjection::Kind, the
levels the C++ SafetyLevel) and the per-fault report of a run (fault_report). The fault sweep,
spasm grid and supervised-step fuzz behind `exoctl safety` are exoctl.safety_sweep, a layer above
exoctl.scenarios, whose runs they use.
"""

from exoctl.safety.faults import (
    FAULT_KINDS,
    ISO_TS_15066_N,
    LEVELS,
    FaultSpec,
    SafetyConfig,
    fault_report,
    level_of,
    oscillation_onset,
)

__all__ = [
    "FAULT_KINDS",
    "ISO_TS_15066_N",
    "LEVELS",
    "FaultSpec",
    "SafetyConfig",
    "fault_report",
    "level_of",
    "oscillation_onset",
]
