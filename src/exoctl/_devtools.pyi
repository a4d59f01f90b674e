from typing import Annotated

import numpy
from numpy.typing import NDArray

import exoctl._core


def benchmark_pipeline(pipeline: exoctl._core.TaskSpacePipeline, q: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], dq: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], forces: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], torques: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')], steps: int) -> dict:
    """
    Per-step times (ns) of the pipeline and of each stage, timed in C++ with steady_clock.
    """

def benchmark_sliding_mode(controller: exoctl._core.SlidingModeForcePosition, steps: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """Per-step times (ns) of SlidingModeForcePosition.update, timed in C++."""

def benchmark_velocity_observer(mjcf_path: str, dt: float, bandwidth_hz: float, force_frame: str, steps: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """
    Per-step times (ns) of VelocityObserver.correct + predict, timed in C++.
    """

def benchmark_impedance_filter(filter: exoctl._core.ImpedanceFilter, steps: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """Per-step times (ns) of ImpedanceFilter.update, timed in C++."""

def fuzz_supervisor(supervisor: exoctl._core.SafetySupervisor, inputs: int, seed: int = 0) -> dict:
    """
    Supervised-step fuzz (benchmarks/supervisor_fuzz.hpp): per-level counts and the count of each violated guarantee (all must be 0).
    """
