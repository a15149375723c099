"""The one place that maps a :class:`~nsea_control.params.Config` to objects.

Profiles, actuator models and controllers are built here from a config's sections, so that the
numerical layers (``profile``, ``model``, ``design``, ``controllers``, ``sim``) never read one.
"""

from __future__ import annotations

from collections.abc import Sequence

from .controllers import (
    CONTROLLER_NAMES,
    Controller,
    DisturbanceObserver,
    FixedGainLQR,
    GainScheduledLQR,
    PIDFeedForward,
)
from .design.lqr import LQRSweep, lqr_sweep
from .design.schedule import fit_schedule
from .exceptions import ConfigError
from .model import ActuatorModel
from .params import Config
from .profile import PolynomialProfile, Profile, profile_from_config

__all__ = [
    "actuator_model",
    "controller_from_name",
    "controllers_from_config",
    "dob_controller",
    "fixed_gain_controller",
    "linear_profile",
    "pid_controller",
    "scheduled_controller",
]


def linear_profile(k: float, alpha_max: float) -> PolynomialProfile:
    """Linear spring ``tau = k alpha`` on ``|alpha| <= alpha_max`` (a linear SEA).

    Parameters
    ----------
    k : float
        Stiffness [Nm/rad], > 0.
    alpha_max : float
        End of the valid range [rad].

    Examples
    --------
    >>> float(linear_profile(30.0, 0.5).tau(0.1))
    3.0
    """
    return PolynomialProfile([float(k)], alpha_max)


def actuator_model(
    config: Config, *, spring: Profile | None = None, output: str = "fixed"
) -> ActuatorModel:
    """The actuator model of a config: the paper's composition with the config's spring.

    Parameters
    ----------
    config : Config
    spring : Profile, optional
        The plant's spring; default ``profile_from_config(config)``.
    output : {"fixed", "imposed"}
        Output side.
    """
    spring = spring if spring is not None else profile_from_config(config)
    return ActuatorModel.paper(config.actuator, spring, output=output)


def _finish(config: Config, law: Controller, sampled: bool | None) -> Controller:
    c = config.controller
    law = law.with_options(current_limit_A=c.current_limit_A)
    if c.sampled if sampled is None else sampled:
        return law.sampled_at(c.rate_hz, c.derivative_filter_hz)
    return law


def scheduled_controller(
    config: Config,
    *,
    law: str | None = None,
    sweep: LQRSweep | None = None,
    profile: Profile | None = None,
    sampled: bool | None = None,
    name: str = "gs",
) -> Controller:
    """The gain-scheduled LQR controller of a config.

    Parameters
    ----------
    config : Config
        Actuator, LQR weights, schedule grid, ``[controller]`` options.
    law : {"exact", "fit", "lut"}, optional
        N2(k) law; default ``config.controller.schedule``. ``"fit"`` uses ``config.schedule.fit``.
    sweep : LQRSweep, optional
        Gain sweep to schedule on; default ``lqr_sweep(config)``.
    profile : Profile, optional
        The controller's model of the spring; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.
    name : str
        Label.

    Returns
    -------
    GainScheduledLQR, or its :class:`~nsea_control.controllers.Sampled` form

    Examples
    --------
    >>> from nsea_control import Config
    >>> ctrl = scheduled_controller(Config())
    >>> ctrl.law, round(float(ctrl.N2(30.0)), 4)
    ('exact', 0.1367)
    """
    law = law or config.controller.schedule
    if law not in ("exact", "fit", "lut"):
        raise ConfigError("law", f"unknown schedule law {law!r}", "exact, fit, lut", "argument")
    sweep = sweep if sweep is not None else lqr_sweep(config)
    form = {"exact": "exact", "lut": "lut"}.get(law, config.schedule.fit)
    fit = fit_schedule(sweep, form, lut_points=config.schedule.lut_points)
    ctrl = GainScheduledLQR(
        name=name,
        profile=profile if profile is not None else profile_from_config(config),
        N1=float(sweep.N1[0]),
        N_FF=float(sweep.N_FF),
        schedule=fit,
        law=law,
    )
    return _finish(config, ctrl, sampled)


def fixed_gain_controller(
    config: Config,
    k: float,
    *,
    name: str | None = None,
    profile: Profile | None = None,
    sampled: bool | None = None,
) -> Controller:
    """A fixed-gain LQR controller designed at stiffness ``k`` [Nm/rad] (eq 8 at ``k``).

    Examples
    --------
    >>> from nsea_control import Config
    >>> round(fixed_gain_controller(Config(), 300.0).N2_fixed, 4)
    0.0565
    """
    sweep = lqr_sweep(config, k=[float(k)])
    ctrl = FixedGainLQR(
        name=name or f"k{k:g}",
        profile=profile if profile is not None else profile_from_config(config),
        N1=float(sweep.N1[0]),
        N2_fixed=float(sweep.N2[0]),
        N_FF=float(sweep.N_FF),
        k_design=float(k),
    )
    return _finish(config, ctrl, sampled)


def pid_controller(
    config: Config,
    *,
    k_design: float | None = None,
    integral_time_s: float = 0.05,
    profile: Profile | None = None,
    sampled: bool | None = None,
    name: str = "pid",
) -> Controller:
    """PID + feed-forward tuned from the LQR at ``k_design`` (default ``k_low``).

    ``Kp = N1``, ``Kd = N2``, ``K_FF = N_FF - N1`` (the LQR without the integrator) and
    ``Ki = Kp / integral_time_s``.
    """
    k = config.controller.k_low if k_design is None else float(k_design)
    if not integral_time_s > 0:
        raise ConfigError("integral_time_s", f"{integral_time_s!r} must be positive",
                          "value > 0 [s]", "argument")  # fmt: skip
    sweep = lqr_sweep(config, k=[k])
    N1, N2 = float(sweep.N1[0]), float(sweep.N2[0])
    ctrl = PIDFeedForward(
        name=name,
        profile=profile if profile is not None else profile_from_config(config),
        Kp=N1, Ki=N1 / integral_time_s, Kd=N2, K_FF=float(sweep.N_FF) - N1,
    )  # fmt: skip
    return _finish(config, ctrl, sampled)


def dob_controller(
    config: Config,
    *,
    cutoff_hz: float = 30.0,
    inner: str = "gs",
    profile: Profile | None = None,
    sampled: bool | None = None,
    name: str = "dob",
) -> Controller:
    """A disturbance observer (Q-filter cut-off ``cutoff_hz`` [Hz]) around ``gs``/``low``/``high``,
    with the config's actuator as the nominal motor model."""
    law = controller_from_name(config, inner, profile=profile, sampled=False)
    act = config.actuator
    ctrl = DisturbanceObserver(
        name=name, inner=law, cutoff_hz=cutoff_hz, I_m=act.I_m, R_m=act.R_m, g_m=act.g_m,
        n=act.n,
    )  # fmt: skip
    return _finish(config, ctrl, sampled)


def controller_from_name(
    config: Config, name: str, *, profile: Profile | None = None, sampled: bool | None = None
) -> Controller:
    """``"gs"``, ``"low"`` or ``"high"`` of a config."""
    if name == "gs":
        return scheduled_controller(config, profile=profile, sampled=sampled)
    if name in ("low", "high"):
        k = config.controller.k_low if name == "low" else config.controller.k_high
        return fixed_gain_controller(config, k, name=name, profile=profile, sampled=sampled)
    raise ConfigError("controllers", f"unknown controller {name!r}", ", ".join(CONTROLLER_NAMES),
                      "argument")  # fmt: skip


def controllers_from_config(
    config: Config,
    names: Sequence[str | Controller] | str | Controller | None = None,
    *,
    profile: Profile | None = None,
    sampled: bool | None = None,
) -> dict[str, Controller]:
    """The compared controllers of a config, by name (``gs``, ``low``, ``high``) or as objects.

    Parameters
    ----------
    config : Config
    names : sequence of str or Controller, optional
        Names among :data:`~nsea_control.controllers.CONTROLLER_NAMES` or controller objects
        (kept as they are); a single name or object is one item. Default
        ``config.step.controllers``.
    profile : Profile, optional
        The named controllers' model of the spring; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled`` for the named controllers.

    Returns
    -------
    dict of str to Controller
    """
    if names is None:
        names = config.step.controllers
    if isinstance(names, str | Controller):
        names = [names]
    names = list(names)
    if not names:
        raise ConfigError("controllers", "is empty", ", ".join(CONTROLLER_NAMES), "argument")
    profile = profile if profile is not None else profile_from_config(config)
    out: dict[str, Controller] = {}
    for item in names:
        ctrl = item if isinstance(item, Controller) else controller_from_name(
            config, item, profile=profile, sampled=sampled)  # fmt: skip
        if ctrl.name in out:
            raise ConfigError("controllers", f"two controllers are named {ctrl.name!r}",
                              "distinct names", "argument")  # fmt: skip
        out[ctrl.name] = ctrl
    return out
