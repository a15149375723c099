"""Linear analysis of the closed loops: linearised loops through python-control, stability."""

from .loop import (
    OperatingPoint,
    closed_loop,
    loop_poles,
    loop_stable,
    operating_point,
    sampled_closed_loop,
)

__all__ = [
    "OperatingPoint",
    "closed_loop",
    "loop_poles",
    "loop_stable",
    "operating_point",
    "sampled_closed_loop",
]
