"""Figure helpers shared by every plotting module.

Figures are laid out by fixed margins in inches (:class:`FixedMargins`), not by matplotlib's
constrained layout: that engine measures every tick label and title once more before the real
drawing, which made it about a third of the time of drawing a report. A figure is saved by
:func:`save_figure` or :func:`png_bytes`, which place its panels and then draw it once (matplotlib
draws a figure that has a layout engine twice when saving it, the first time without rendering,
for engines that measure what they place; fixed margins measure nothing). Log axes get
plain-number tick labels (:func:`plain_log_ticks`): the default ``10^x`` labels go through the
mathtext parser.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.layout_engine import LayoutEngine
from matplotlib.ticker import LogFormatter

__all__ = [
    "MARGINS_IN",
    "FixedMargins",
    "new_axes",
    "new_figure",
    "plain_log_ticks",
    "plain_number",
    "png_bytes",
    "render_pngs",
    "save_figure",
]

MARGINS_IN = (0.85, 0.25, 0.6, 0.45)
"""Default ``(left, right, bottom, top)`` margins of a figure [inch]: room for the tick labels
and the axis label on the left and at the bottom, for a title at the top."""
_GAP_IN = {"w": 0.85, "w_shared": 0.3, "h": 0.8, "h_shared": 0.45}
"""Gaps between panels [inch]: with their own tick and axis labels, or sharing the axis."""
_SUPTITLE_IN = 0.35
"""Extra room at the top for a figure title [inch]."""


class FixedMargins(LayoutEngine):
    """Lays a figure's grid of panels out by fixed margins and gaps in inches, at draw time
    (so a figure title added after the panels gets its room).

    Parameters
    ----------
    margins : (float, float, float, float), optional
        ``(left, right, bottom, top)`` [inch]; default :data:`MARGINS_IN`.
    sharex, sharey : bool
        Whether the panels share the axis (a smaller gap between them).
    """

    _adjust_compatible = True
    _colorbar_gridspec = True

    def __init__(self, margins: Sequence[float] | None = None, *, sharex=False, sharey=False):
        super().__init__()
        self._params = {"margins": tuple(margins or MARGINS_IN), "sharex": bool(sharex),
                        "sharey": bool(sharey)}  # fmt: skip

    def set(self, **kwargs) -> None:
        """Change ``margins``, ``sharex`` or ``sharey``."""
        self._params.update(kwargs)

    def execute(self, fig: Figure) -> None:
        """Place the panels of ``fig``'s first grid."""
        w, h = fig.get_size_inches()
        left, right, bottom, top = self._params["margins"]
        top += _SUPTITLE_IN if fig.get_suptitle() else 0.0
        gap_w = _GAP_IN["w_shared" if self._params["sharey"] else "w"]
        gap_h = _GAP_IN["h_shared" if self._params["sharex"] else "h"]
        specs = [a.get_subplotspec() for a in fig.axes if a.get_subplotspec() is not None]
        top_grid = specs[0].get_topmost_subplotspec().get_gridspec() if specs else None
        nrows, ncols = top_grid.get_geometry() if top_grid is not None else (1, 1)
        panel_w = max((w - left - right - (ncols - 1) * gap_w) / ncols, 0.1)
        panel_h = max((h - bottom - top - (nrows - 1) * gap_h) / nrows, 0.1)
        fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h,
                            top=1 - top / h, wspace=gap_w / panel_w,
                            hspace=gap_h / panel_h)  # fmt: skip


def new_figure(
    nrows: int = 1,
    ncols: int = 1,
    figsize=(7.0, 4.5),
    *,
    sharex: bool = False,
    sharey: bool | str = False,
    margins: Sequence[float] | None = None,
    **subplots_kw,
) -> tuple[Figure, Axes | np.ndarray]:
    """``(figure, axes)`` of a new figure with a grid of panels laid out by fixed margins
    (:class:`FixedMargins`).

    Parameters
    ----------
    nrows, ncols : int
        Panels per column and per row.
    figsize : (float, float)
        Width and height [inch].
    sharex, sharey : bool or str
        As :meth:`matplotlib.figure.Figure.subplots`; a shared axis needs a smaller gap.
    margins : (float, float, float, float), optional
        ``(left, right, bottom, top)`` [inch]; default :data:`MARGINS_IN`.
    **subplots_kw
        Passed to :meth:`~matplotlib.figure.Figure.subplots` (``squeeze``,
        ``height_ratios``, ...).
    """
    engine = FixedMargins(margins, sharex=bool(sharex), sharey=bool(sharey))
    fig = Figure(figsize=figsize, layout=engine)
    axes = fig.subplots(nrows, ncols, sharex=sharex, sharey=sharey, **subplots_kw)
    return fig, axes


def new_axes(
    ax: Axes | None = None,
    *,
    nrows: int = 1,
    ncols: int = 1,
    figsize=(7.0, 4.5),
    sharex: bool = False,
) -> tuple[Figure, Axes | np.ndarray]:
    """``(figure, axes)``: the given axes and its figure, or a new figure with a grid of axes
    (:func:`new_figure`)."""
    if ax is not None:
        return ax.figure, ax
    return new_figure(nrows, ncols, figsize, sharex=sharex)


def plain_number(value: float, _pos=None) -> str:
    """``0.01``, ``1``, ``1000``; outside that span a power of ten as ``1e5``, ``1e-4``."""
    if value == 0 or 1e-3 <= abs(value) < 1e4:
        return f"{value:g}"
    mantissa, exponent = f"{value:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


class _PlainLogFormatter(LogFormatter):
    """matplotlib's log-axis labels (decades; some minor ticks on a short axis) as
    plain numbers (:func:`plain_number`)."""

    def _num_to_string(self, x, vmin, vmax):
        return plain_number(x)


def plain_log_ticks(axes, *, x: bool = True, y: bool = False) -> None:
    """Label the ticks of log axes as plain numbers (1, 10, 100; 0.01; 1e5): decades, and
    minor ticks too where an axis spans too few decades to show more than one or two.

    Parameters
    ----------
    axes : Axes or array of Axes
    x, y : bool
        Which axes are logarithmic.
    """
    for a in np.atleast_1d(axes).ravel():
        for axis in [ax for ax, on in ((a.xaxis, x), (a.yaxis, y)) if on]:
            axis.set_major_formatter(_PlainLogFormatter())
            axis.set_minor_formatter(_PlainLogFormatter(labelOnlyBase=False))


@contextlib.contextmanager
def _laid_out(fig: Figure) -> Iterator[None]:
    """``fig`` with its panels placed by its :class:`FixedMargins` and no layout engine while
    the block runs (so that saving draws it once); other figures as they are."""
    engine = fig.get_layout_engine()
    if not isinstance(engine, FixedMargins):
        yield
        return
    engine.execute(fig)
    with mpl.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)
    try:
        yield
    finally:
        fig.set_layout_engine(engine)


def save_figure(fig: Figure, path, *, dpi: int = 130) -> None:
    """Save ``fig`` as PNG at ``path`` (a path or a binary file) at ``dpi`` [dots per inch]."""
    with _laid_out(fig):
        fig.savefig(path, dpi=dpi, format="png")


def png_bytes(fig: Figure, *, dpi: int = 110) -> bytes:
    """PNG bytes of ``fig`` at ``dpi`` [dots per inch]."""
    buf = io.BytesIO()
    save_figure(fig, buf, dpi=dpi)
    return buf.getvalue()


def render_pngs(make_figures: Callable[[], Sequence[Any]], dpi: int = 110) -> list[bytes]:
    """Call ``make_figures`` and encode each figure it returns as PNG (:func:`png_bytes`)."""
    return [png_bytes(f, dpi=dpi) for f in make_figures()]
