"""All figures of the toolbox (matplotlib). Computation modules never import this package.

Convention: every function takes the result object(s) and ``ax=None``; with ``ax=None`` it makes
a new :class:`matplotlib.figure.Figure` (no pyplot state, safe in scripts and servers), otherwise it
draws into the given axes. It returns the figure. One module per area (gains, element, simulation);
all are re-exported here.
"""

from .base import new_axes, save_figure
from .gains import plot_gains

__all__ = ["new_axes", "plot_gains", "save_figure"]
