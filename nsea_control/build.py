"""The one module that maps a :class:`~nsea_control.params.Config` to objects.

Numerics (profiles, the magnet element, the LQR design, ...) take plain parameters and objects
and never import :mod:`nsea_control.config` or this module; the factories here read a config's
sections and build those objects, and the commands, the report and the studies call them.
Every factory also takes the path or the shipped name of a config (resolved by
:func:`nsea_control.config.as_config`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .config import as_config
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
from .profile import PolynomialProfile, Profile, SinhProfile, TableProfile

if TYPE_CHECKING:  # pragma: no cover
    from .design.schedule import ScheduleDesign
    from .element import ElementProfile

__all__ = [
    "actuator_model",
    "controller_from_name",
    "controllers_from_config",
    "dob_controller",
    "element_profile_from_config",
    "fixed_gain_controller",
    "linear_profile",
    "pid_controller",
    "profile_from_config",
    "schedule_design",
    "scheduled_controller",
]


def profile_from_config(config: Config | str | Path) -> Profile:
    """Build the profile a config asks for (``[profile] kind``).

    Parameters
    ----------
    config : Config, or a config path or shipped name
        ``kind = "element"`` needs its ``[element]`` section.

    Returns
    -------
    Profile
        A :class:`~nsea_control.profile.SinhProfile`, ``PolynomialProfile``, ``TableProfile``
        or :class:`~nsea_control.element.ElementProfile`.

    Raises
    ------
    ConfigError
        Naming the config file (or ``--set``) and the field, for a profile that is not
        physically plausible (see the profile classes) or a missing ``[element]``.

    Examples
    --------
    >>> profile_from_config("paper_sim").describe()["k0"]
    30.0
    """
    config = as_config(config)
    p = config.profile
    try:
        if p.kind == "sinh":
            return SinhProfile(p.k0, p.lam, p.alpha_max)
        if p.kind == "polynomial":
            return PolynomialProfile(p.coeffs, p.alpha_max)
        if p.kind == "table":
            return TableProfile.from_csv(p.csv)
    except ConfigError as exc:
        raise _attributed(exc, "profile", config) from None
    return element_profile_from_config(config)


def element_profile_from_config(
    config: Config | str | Path, *, use_cache: bool = True
) -> ElementProfile:
    """The slice-model profile of a config's ``[element]`` section.

    Parameters
    ----------
    config : Config, or a config path or shipped name
    use_cache : bool
        Use the disk cache of physics force curves.

    Returns
    -------
    ElementProfile

    Raises
    ------
    ConfigError
        When the config has no ``[element]`` section, or its element is not physically
        plausible (negative stiffness, a torque that is not odd and increasing); the message
        names the config file and the field.
    """
    from .element import element_profile

    config = as_config(config)
    if config.element is None:
        wanted = config.profile.kind == "element"  # else a command that needs an element
        key = "profile.kind" if wanted else "element"
        raise ConfigError(
            key,
            "the config has no [element] section" + (" (kind 'element' needs one)" * wanted),
            "a config with [element], e.g. prototype_box, arc_r40, arc_r63",
            config.origin(key) if wanted else _origin(config),
        )
    try:
        return element_profile(config.element, use_cache=use_cache)
    except ConfigError as exc:
        raise _attributed(exc, "element", config) from None


def schedule_design(
    config: Config | str | Path,
    *,
    engine: str | None = None,
    form: str | None = None,
    profile: Profile | None = None,
) -> ScheduleDesign:
    """A config's gain-schedule design with the coverage of its element profile.

    :func:`nsea_control.design.schedule.schedule_design` with ``profile`` defaulting to
    :func:`profile_from_config` (what ``nsea gains`` and the report run).

    Parameters
    ----------
    config : Config, or a config path or shipped name
    engine : {"closed-form", "python-control"}, optional
        Default ``[lqr] engine``.
    form : str, optional
        Exported law; default ``[schedule] fit``.
    profile : Profile, optional
        Element profile whose coverage is reported; default the config's.

    Returns
    -------
    ScheduleDesign

    Examples
    --------
    >>> design = schedule_design("paper_sim")
    >>> design.fit.form, round(design.coverage["tau_at_k_max_Nm"], 2)
    ('power', 12.34)
    """
    from .design.schedule import schedule_design as design

    config = as_config(config)
    profile = profile if profile is not None else profile_from_config(config)
    return design(config, engine=engine, form=form, profile=profile)


def _origin(config: Config) -> str:
    """What an error about a config as a whole names as its source: the file with its --set."""
    return config.source


def _attributed(exc: ConfigError, section: str, config: Config) -> ConfigError:
    """``exc`` with its key under ``section.`` and the config as its source.

    Keeps a data file's own source (``p.csv: line 3: ...``); a key the profile classes name
    bare (``k0``) gets its section (``profile.k0``). The source of a field is the config file,
    or ``--set`` when an override set that field (:meth:`Config.origin`); of a whole section
    (``element: is not a spring``) the file with the overrides applied to it.
    """
    if exc.source and exc.source != "argument":
        return exc
    key = exc.key
    if key and key != section and not key.startswith((f"{section}.", "line ")):
        key = f"{section}.{key}"
    source = config.source if key in (section, "") else config.origin(key)
    return type(exc)(key, exc.problem, exc.allowed, source)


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
    config: Config | str | Path, *, spring: Profile | None = None, output: str = "fixed"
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
    config = as_config(config)
    spring = spring if spring is not None else profile_from_config(config)
    return ActuatorModel.paper(config.actuator, spring, output=output)


def _finish(config: Config, law: Controller, sampled: bool | None) -> Controller:
    c = config.controller
    law = law.with_options(current_limit_A=c.current_limit_A)
    if c.sampled if sampled is None else sampled:
        return law.sampled_at(c.rate_hz, c.derivative_filter_hz)
    return law


def scheduled_controller(
    config: Config | str | Path,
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
    config = as_config(config)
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
    config: Config | str | Path,
    k: float,
    *,
    name: str | None = None,
    profile: Profile | None = None,
    sampled: bool | None = None,
) -> Controller:
    """A fixed-gain LQR controller designed at stiffness ``k`` [Nm/rad] (eq 8 at ``k``).

    Parameters
    ----------
    config : Config or str or path
        Actuator, LQR weights, ``[controller]`` options.
    k : float
        Design stiffness [Nm/rad].
    name : str, optional
        Label; default ``"k<k>"``, e.g. ``"k300"``.
    profile : Profile, optional
        The controller's model of the spring; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.

    Returns
    -------
    FixedGainLQR, or its :class:`~nsea_control.controllers.Sampled` form

    Examples
    --------
    >>> from nsea_control import Config
    >>> round(fixed_gain_controller(Config(), 300.0).N2_fixed, 4)
    0.0565
    """
    config = as_config(config)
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
    config: Config | str | Path,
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

    Parameters
    ----------
    config : Config or str or path
        Actuator, LQR weights, ``[controller]`` options (``k_low``).
    k_design : float, optional
        Stiffness of the LQR the gains come from [Nm/rad]; default ``config.controller.k_low``.
    integral_time_s : float
        Integral time ``Kp / Ki`` [s], > 0.
    profile : Profile, optional
        The controller's model of the spring; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.
    name : str
        Label.

    Returns
    -------
    PIDFeedForward, or its :class:`~nsea_control.controllers.Sampled` form
    """
    config = as_config(config)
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
    config: Config | str | Path,
    *,
    cutoff_hz: float = 30.0,
    inner: str = "gs",
    profile: Profile | None = None,
    sampled: bool | None = None,
    name: str = "dob",
) -> Controller:
    """A disturbance observer (Q-filter cut-off ``cutoff_hz`` [Hz]) around ``gs``/``low``/``high``,
    with the config's actuator as the nominal motor model.

    Parameters
    ----------
    config : Config or str or path
        Actuator (the observer's nominal model), LQR weights, ``[controller]`` options.
    cutoff_hz : float
        Cut-off of the observer's Q-filter [Hz].
    inner : {"gs", "low", "high"}
        The law the observer wraps (:func:`controller_from_name`).
    profile : Profile, optional
        The controller's model of the spring; default ``profile_from_config(config)``.
    sampled : bool, optional
        Override ``config.controller.sampled``.
    name : str
        Label.

    Returns
    -------
    DisturbanceObserver, or its :class:`~nsea_control.controllers.Sampled` form
    """
    config = as_config(config)
    law = controller_from_name(config, inner, profile=profile, sampled=False)
    act = config.actuator
    ctrl = DisturbanceObserver(
        name=name, inner=law, cutoff_hz=cutoff_hz, I_m=act.I_m, R_m=act.R_m, g_m=act.g_m,
        n=act.n,
    )  # fmt: skip
    return _finish(config, ctrl, sampled)


def controller_from_name(
    config: Config | str | Path,
    name: str,
    *,
    profile: Profile | None = None,
    sampled: bool | None = None,
) -> Controller:
    """``"gs"``, ``"low"`` or ``"high"`` of a config."""
    config = as_config(config)
    if name == "gs":
        return scheduled_controller(config, profile=profile, sampled=sampled)
    if name in ("low", "high"):
        k = config.controller.k_low if name == "low" else config.controller.k_high
        return fixed_gain_controller(config, k, name=name, profile=profile, sampled=sampled)
    raise ConfigError("controllers", f"unknown controller {name!r}", ", ".join(CONTROLLER_NAMES),
                      "argument")  # fmt: skip


def controllers_from_config(
    config: Config | str | Path,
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
    config = as_config(config)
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
