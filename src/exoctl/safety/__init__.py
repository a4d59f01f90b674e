"""Safety in one place: the C++ SafetySupervisor's levels (exoctl/safety.hpp; its parameters are
filled by exoctl.core_params.safety_params), fault injection (FaultSpec; the kinds are the C++
FaultInjection::Kind, the levels the C++ SafetyLevel) and the per-fault report of a run
(fault_report). The fault sweep, spasm grid and supervised-step fuzz behind `exoctl safety` are
exoctl.safety_sweep, a layer above exoctl.scenarios, whose runs they use.
"""

from exoctl.safety.faults import (
    FAULT_KINDS,
    ISO_TS_15066_N,
    LEVELS,
    FaultSpec,
    fault_report,
    level_of,
    oscillation_onset,
)

__all__ = [
    "FAULT_KINDS",
    "ISO_TS_15066_N",
    "LEVELS",
    "FaultSpec",
    "fault_report",
    "level_of",
    "oscillation_onset",
]
