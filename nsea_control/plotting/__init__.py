"""All figures of the toolbox (matplotlib). Computation modules never import this package.

Convention: every function takes the result object(s) and ``ax=None``; with ``ax=None`` it makes
a new :class:`matplotlib.figure.Figure` (no pyplot state, safe in scripts and servers), otherwise it
draws into the given axes. It returns the figure. One module per area (gains, element, simulation,
logs); all are re-exported here.
"""

from .base import new_axes, save_figure
from .certificate import plot_certified_rates, plot_frozen, plot_rate_certificates
from .element import (
    plot_beta_max,
    plot_element,
    plot_force_curve,
    plot_measured_fit,
    plot_n_study,
    plot_r2_study,
    plot_slice_vs_3d,
)
from .gains import plot_discrete_gains, plot_gains
from .logs import plot_log_bode, plot_log_overlay, plot_log_response, plot_log_transparency
from .montecarlo import plot_montecarlo, plot_montecarlo_bode, plot_sensitivity
from .simulation import (
    plot_simulation,
    plot_step_study,
    plot_tracking_study,
    plot_transparency_study,
)

__all__ = [
    "new_axes",
    "plot_beta_max",
    "plot_certified_rates",
    "plot_discrete_gains",
    "plot_element",
    "plot_force_curve",
    "plot_frozen",
    "plot_gains",
    "plot_log_bode",
    "plot_log_overlay",
    "plot_log_response",
    "plot_log_transparency",
    "plot_measured_fit",
    "plot_montecarlo",
    "plot_montecarlo_bode",
    "plot_n_study",
    "plot_r2_study",
    "plot_rate_certificates",
    "plot_sensitivity",
    "plot_simulation",
    "plot_slice_vs_3d",
    "plot_step_study",
    "plot_tracking_study",
    "plot_transparency_study",
    "save_figure",
]
