"""Figures the report needs that no study provides itself."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .base import new_axes

__all__ = ["plot_profile"]


def plot_profile(
    profile,
    *,
    title: str = "",
    n: int = 401,
    k_margin: float = 0.0,
    ax: Sequence[Axes] | None = None,
) -> Figure:
    """Torque and stiffness of an element profile over its deflection range.

    Parameters
    ----------
    profile : Profile
        Any :class:`~nsea_control.profile.Profile` (``curve(n)`` gives alpha [rad], tau [Nm],
        k [Nm/rad]).
    title : str
        Figure title.
    n : int
        Number of deflections drawn.
    k_margin : float
        Stiffness is drawn only where ``|alpha| <= alpha_max - k_margin`` [rad] (a magnet
        element's stiffness is unbounded at contact).
    ax : pair of Axes, optional
        Axes for torque and stiffness; new figure when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        fig, (ax1, ax2) = new_axes(nrows=2, sharex=True, figsize=(7.0, 5.5))
    else:
        ax1, ax2 = ax
        fig = ax1.figure
    alpha, tau, k = profile.curve(n)
    deg = np.degrees(alpha)
    ax1.plot(deg, tau, color="C0", lw=2)
    ax1.set_ylabel("torque tau [Nm]")
    ax1.grid(True, alpha=0.3)
    if title:
        ax1.set_title(title)
    keep = np.abs(alpha) <= max(abs(profile.alpha_min), abs(profile.alpha_max)) - k_margin
    ax2.plot(np.degrees(alpha[keep]), k[keep], color="C1", lw=2)
    ax2.set_xlabel("deflection alpha [deg]")
    ax2.set_ylabel("stiffness k [Nm/rad]")
    ax2.grid(True, alpha=0.3)
    return fig
