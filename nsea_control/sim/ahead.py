"""Compile a run's integrator kernel in a forked child while the run goes on.

The first run after an install compiles the simulator: the integrator kernel (about 45 s for
the paper's, see :mod:`~nsea_control.sim.integrator`) and, before it is first called, the
rest-state solver and the step guard's linearisation (about 20 s), one after the other on one
core. :func:`compile_ahead` forks a child that compiles the kernel of a scenario into the disk
cache (one scenario of two steps) while the parent compiles the rest and starts its study; the
parent's first integration with that kernel waits for the child
(:func:`~nsea_control.sim.integrator.expect_compiled`) and loads the kernel from the cache.

Nothing is forked when every kernel is cached already or a fork is not safe
(:func:`~nsea_control.background.can_fork`); when the child fails, the parent compiles the
kernel itself, as it would have without it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._jit import STATE_SIZES, state_template
from ..background import ForkedCall, can_fork
from .integrator import expect_compiled, kernel, kernel_is_cached, kernel_size
from .signals import FixedMotion, StepSignal

__all__ = ["compile_ahead"]


def _batch(model, controller, dt: float):
    """A one-scenario step batch of ``model`` and ``controller``, and its kernel's size."""
    from .simulate import _outputs, _pack_batch

    bt = _pack_batch([model], [controller], StepSignal(0.0, 0.0, 0.0), FixedMotion(),
                     np.full(1, float(dt)), None, ids=np.arange(1))  # fmt: skip
    out = _outputs(1, 2, (), 1, None, None, bt.dt)
    return bt, out, kernel_size(bt, len(state_template(model.n_states)))


def _compile(bt, out, size: int) -> int:
    kernel(size)(bt, out, 2, 0, 1)
    return size


def compile_ahead(scenario: Callable[[], tuple[Any, Any, float]]) -> int:
    """Fork a child that compiles the integrator kernel of ``scenario() = (model, controller,
    dt [s])`` unless it is cached; returns the kernel's state size, 0 when nothing was forked.

    ``scenario`` is called only when some kernel is not cached (a first run); an exception of it
    forks nothing (the run that builds the same objects reports it)."""
    if not can_fork() or all(kernel_is_cached(n) for n in STATE_SIZES):
        return 0
    try:
        bt, out, size = _batch(*scenario())
    except Exception:  # a model that cannot be built: the run itself says why
        return 0
    if kernel_is_cached(size):
        return 0
    call = ForkedCall(lambda: _compile(bt, out, size))
    if not call.forked:
        return 0
    expect_compiled(size, call)
    return size
