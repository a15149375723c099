"""Measured logs through the studies' protocol (``nsea analyze``).

One responsibility per module: :mod:`.read` (the CSV, vectorised, every refusal naming its line
or column), :mod:`.units` (logs in ms, Nmm, degrees), :mod:`.resample` (a uniform grid),
:mod:`.detect` (steps, stepped sines, a chirp, imposed motion), :mod:`.spectral` (H1 estimate
with coherence), :mod:`.measures` (the studies' figures on a test window), :mod:`.model` (the
config's simulation of the same tests), :mod:`.analysis` (all of it, and the comparison).
Computation only: figures are in :mod:`nsea_control.plotting.logs`, files in
:mod:`nsea_control.commands.analyze`.
"""

from .analysis import LogAnalysis, analyze_log, comparison_rows
from .detect import ChirpTest, Detection, LogTest, MotionTest, SineTest, StepTest, detect_tests
from .measures import BodeCurve, LogMetrics, TransparencyCurve, Window, measure_tests
from .read import OPTIONAL_COLUMNS, REQUIRED_COLUMNS, MeasuredLog, read_log
from .resample import Resampling, UniformLog, resample_log
from .spectral import SpectralEstimate, band_average, h1_estimate

__all__ = [
    "OPTIONAL_COLUMNS",
    "REQUIRED_COLUMNS",
    "BodeCurve",
    "ChirpTest",
    "Detection",
    "LogAnalysis",
    "LogMetrics",
    "LogTest",
    "MeasuredLog",
    "MotionTest",
    "Resampling",
    "SineTest",
    "SpectralEstimate",
    "StepTest",
    "TransparencyCurve",
    "UniformLog",
    "Window",
    "analyze_log",
    "band_average",
    "comparison_rows",
    "detect_tests",
    "h1_estimate",
    "measure_tests",
    "read_log",
    "resample_log",
]
