"""Figure helpers shared by every plotting module."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["new_axes", "save_figure"]


def new_axes(
    ax: Axes | None = None,
    *,
    nrows: int = 1,
    ncols: int = 1,
    figsize=(7.0, 4.5),
    sharex: bool = False,
) -> tuple[Figure, Axes | np.ndarray]:
    """``(figure, axes)``: the given axes and its figure, or a new figure with a grid of axes."""
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=True)
    return fig, axes


def save_figure(fig: Figure, path, *, dpi: int = 130) -> None:
    """Save ``fig`` as PNG at ``path``."""
    fig.savefig(path, dpi=dpi, format="png")
