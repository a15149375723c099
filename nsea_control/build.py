"""The one module that maps a :class:`~nsea_control.params.Config` to objects.

Numerics (profiles, the magnet element, the LQR design, ...) take plain parameters and objects
and never import :mod:`nsea_control.config` or this module; the factories here read a config's
sections and build those objects, and the commands, the report and the studies call them.
Every factory also takes the path or the shipped name of a config (resolved by
:func:`nsea_control.config.as_config`).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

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
from .exceptions import ConfigError, DesignError, DesignFieldError
from .model import (
    ActuatorModel,
    CurrentLoopDrive,
    Gearbox,
    IdealCurrentSource,
    Load,
    Sensors,
    StribeckFriction,
)
from .params import Config, check_hardware
from .plant import linear_coefficients
from .profile import PolynomialProfile, Profile, SinhProfile, TableProfile, scaled_profile

if TYPE_CHECKING:  # pragma: no cover
    from .design.discrete import DiscreteScheduleDesign
    from .design.schedule import ScheduleDesign
    from .element import ElementProfile

__all__ = [
    "ALPHA_RESOLUTION",
    "EXACT_TABLE_POINTS",
    "actuator_model",
    "check_discrete_controller",
    "controller_from_name",
    "controllers_from_config",
    "discrete_method",
    "discrete_schedule_design",
    "discrete_scheduled_controller",
    "dob_controller",
    "element_profile_from_config",
    "fixed_gain_controller",
    "linear_profile",
    "pid_controller",
    "plant_profile",
    "profile_from_config",
    "schedule_design",
    "scheduled_controller",
    "sensors_from_config",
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


def plant_profile(config: Config | str | Path, belief: Profile | None = None) -> Profile:
    """The plant's true spring (``[plant]``): the controllers' belief unless the config makes
    them differ (model mismatch).

    Parameters
    ----------
    config : Config, or a config path or shipped name
    belief : Profile, optional
        The controllers' profile; default ``profile_from_config(config)``.

    Returns
    -------
    Profile
        ``belief`` itself for ``profile = "model"``; the table ``profile_csv`` for ``"csv"``
        (measured-style ``alpha_rad,tau_Nm`` or ``alpha_deg,tau_Nm`` points, errors naming the
        file and line); ``belief`` with its torque times ``stiffness_scale`` for ``"scaled"``.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", ["plant.profile='scaled'", "plant.stiffness_scale=0.5"])
    >>> plant_profile(cfg).describe()["k0"], profile_from_config(cfg).describe()["k0"]
    (15.0, 30.0)
    """
    config = as_config(config)
    p = config.plant
    if p.profile == "csv":
        try:
            return TableProfile.from_csv(p.profile_csv)
        except ConfigError as exc:
            raise _attributed(exc, "plant", config) from None
    belief = belief if belief is not None else profile_from_config(config)
    return scaled_profile(belief, p.stiffness_scale) if p.profile == "scaled" else belief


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


def discrete_method(config: Config | str | Path) -> str:
    """The sampled-data method of a config: ``[controller] design``, ``"lqrd"`` when that is
    ``"continuous"``.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> discrete_method("paper_sim"), discrete_method(
    ...     load_config("paper_sim", overrides=["controller.design=dlqr"]))
    ('lqrd', 'dlqr')
    """
    config = as_config(config)
    return "lqrd" if config.controller.design == "continuous" else config.controller.design


_RATE = "controller.rate_hz"
_SIGN_SEARCH_HZ = 1e6  # where the search for the lowest rate with one-signed gains gives up


def _check_rate(config: Config, rate_hz: float) -> None:
    """Refuse a rate at or below the first pathological rate of the stiffest grid point,
    naming ``controller.rate_hz`` (the design engine would name its argument ``Ts``)."""
    from .design.discrete import pathological_period

    k_max = float(config.schedule.grid()[-1])
    T_path = pathological_period(config.actuator, k_max)
    if 1.0 / rate_hz >= T_path:
        raise DesignFieldError(
            _RATE,
            f"{rate_hz:g} Hz samples the stiffest grid point (k = {k_max:g} Nm/rad) at or beyond "
            f"its first pathological period pi/omega_d = {T_path:.4g} s, where zero-order hold "
            "loses controllability",
            f"rate_hz > {1.0 / T_path:.4g} Hz, or a lower schedule.k_max",
            config.origin(_RATE),
        )


def _sign_changes(config: Config, rate_hz: float, method: str, delay: bool) -> str | None:
    """The first scheduled discrete gain that changes sign over the grid at ``rate_hz``
    (a law fitted to the relative error cannot represent it), described, or ``None``."""
    from .design.discrete import discrete_lqr_sweep_from

    s = discrete_lqr_sweep_from(config, Ts=1.0 / rate_hz, method=method, delay=delay)
    u = "A" if config.actuator.input == "current" else "Nm"
    units = {"N1d": f" {u}/Nm", "N2d": f" {u} s/Nm", "N_ud": ""}
    for gain in ("N1d", "N2d", "N_ud") if delay else ("N1d", "N2d"):
        g = getattr(s, gain)
        if not (np.all(g > 0) or np.all(g < 0)):
            return f"{gain} ({g.min():.3g} to {g.max():.3g}{units[gain]})"
    return None


def _ceil4(x: float) -> str:
    """``x`` rounded up to 4 significant digits, so that the bound printed is still allowed."""
    if not math.isfinite(x):
        return f"{x:g}"
    scale = 10.0 ** (math.floor(math.log10(x)) - 3)
    return f"{math.ceil(x / scale) * scale:.4g}"


def _lowest_one_signed_rate(config: Config, rate_hz: float, method: str, delay: bool) -> float:
    """The lowest rate above ``rate_hz`` at which every scheduled gain keeps one sign over the
    grid, to 0.1 % (bisection; ``inf`` when none below :data:`_SIGN_SEARCH_HZ`)."""
    lo, hi = rate_hz, 2.0 * rate_hz
    while _sign_changes(config, hi, method, delay):
        lo, hi = hi, 2.0 * hi
        if hi > _SIGN_SEARCH_HZ:
            return float("inf")
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _sign_changes(config, mid, method, delay) else (lo, mid)
    return hi


def discrete_schedule_design(
    config: Config | str | Path,
    *,
    rate_hz: float | None = None,
    method: str | None = None,
    delay: bool | None = None,
    form: str | None = None,
    profile: Profile | None = None,
    every_law: bool = True,
) -> DiscreteScheduleDesign:
    """A config's sampled-data gain schedule (what ``nsea gains --discrete`` exports).

    :func:`nsea_control.design.discrete.discrete_schedule_design` with the rate, method and
    delay of ``[controller]`` and the coverage of the config's profile. A rate the design
    refuses is a :class:`~nsea_control.exceptions.DesignFieldError` naming
    ``controller.rate_hz`` and the rates allowed: at or below the first pathological rate of
    the stiffest grid point (zero-order hold loses controllability), a Riccati equation without
    a stabilising solution, or gains that change sign over the grid (too slow a rate for the
    fitted laws).

    Parameters
    ----------
    config : Config, or a config path or shipped name
    rate_hz : float, optional
        Controller rate [Hz]; default ``[controller] rate_hz``.
    method : {"lqrd", "dlqr"}, optional
        Default :func:`discrete_method`.
    delay : bool, optional
        One sample of computation delay; default ``[controller] delay_samples == 1``.
    form : {"power", "rational", "rational2", "lut"}, optional
        Exported law of every gain; default ``[schedule] fit`` (which must not be ``"exact"``).
    profile : Profile, optional
        Element profile whose coverage is reported; default the config's.
    every_law : bool
        Fit every law to every gain (default), or the exported one only (a controller's).

    Returns
    -------
    DiscreteScheduleDesign

    Examples
    --------
    >>> d = discrete_schedule_design("paper_sim", form="rational2")
    >>> d.sweep.rate_hz, d.sweep.method, d.sweep.delay, d.gains
    (200.0, 'lqrd', False, ('N1d', 'N2d'))
    """
    from .design.discrete import discrete_schedule_design as design

    config = as_config(config)
    rate = float(config.controller.rate_hz if rate_hz is None else rate_hz)
    method = method or discrete_method(config)
    delay = bool(config.controller.delay_samples) if delay is None else bool(delay)
    _refuse_discrete_design(config, rate, method, delay, form)
    profile = profile if profile is not None else profile_from_config(config)
    with _rate_named(config, rate):
        return design(config, Ts=1.0 / rate, method=method, delay=delay, form=form,
                      profile=profile, every_law=every_law)  # fmt: skip


@contextlib.contextmanager
def _rate_named(config: Config, rate: float):
    """A refusal of the design engine (its argument ``Ts``) as one of ``controller.rate_hz``."""
    try:
        yield
    except DesignError as exc:
        if isinstance(exc, ConfigError) and exc.key == _RATE:
            raise
        problem = exc.problem if isinstance(exc, ConfigError) else str(exc)
        raise DesignFieldError(_RATE, f"{rate:g} Hz: {problem}",
                               f"a rate_hz whose discrete design is well posed "
                               f"(> {1.0 / _period_bound(config):.4g} Hz)",
                               config.origin(_RATE)) from None  # fmt: skip


def _refuse_discrete_design(config: Config, rate: float, method: str, delay: bool,
                            form: str | None) -> None:  # fmt: skip
    """What :func:`discrete_schedule_design` refuses before it designs (each a few ms): the
    continuous-only ``"exact"`` fit, a rate at or below the pathological one, gains that change
    sign over the grid, an ill-posed sweep."""
    from .design.schedule import GAIN_FORMS

    if form is None and config.schedule.fit not in GAIN_FORMS:
        raise ConfigError(
            "schedule.fit",
            f"{config.schedule.fit!r} is the continuous N2 law only; the discrete gains have no "
            "closed form",
            ", ".join(GAIN_FORMS) + " with a discrete design",
            config.origin("schedule.fit"),
        )
    _check_rate(config, rate)
    with _rate_named(config, rate):
        changed = _sign_changes(config, rate, method, delay)
        if changed:
            lowest = _lowest_one_signed_rate(config, rate, method, delay)
            raise DesignFieldError(
                _RATE,
                f"at {rate:g} Hz the discrete gain {changed} changes sign over the grid: a law "
                "fitted to its relative error cannot represent it (the rate is too slow for "
                "this actuator)",
                f"rate_hz >= {_ceil4(lowest)} Hz, where every gain keeps one sign over "
                f"[{config.schedule.grid()[0]:g}, {config.schedule.grid()[-1]:g}] Nm/rad",
                config.origin(_RATE),
            )


def _period_bound(config: Config) -> float:
    from .design.discrete import pathological_period

    return pathological_period(config.actuator, float(config.schedule.grid()[-1]))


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
    config: Config | str | Path, *, spring: Profile | None = None, output: str | None = None
) -> ActuatorModel:
    """The actuator model of a config: the paper's composition with the config's spring and the
    components its sections turn on.

    ``[drive]`` with ``kind = "current_loop"`` puts the motor electrics (``[motor]``) and a PI
    current loop in place of the ideal current source; ``[friction]`` with ``tau_s_Nm > 0``
    adds Coulomb and Stribeck friction to the viscous ``actuator.R_m``; ``[load]`` with a
    finite ``J_L`` puts a load on the output; ``[gearbox]`` makes the gear lossy
    (``efficiency < 1``) or adds backlash (``backlash_deg > 0``).

    Parameters
    ----------
    config : Config
    spring : Profile, optional
        The plant's spring; default :func:`plant_profile` (the ``[profile]`` unless ``[plant]``
        replaces it).
    output : {"fixed", "imposed", "load"}, optional
        Output side; default the config's (a load when ``[load]`` is on, else fixed).

    Raises
    ------
    ConfigError
        For a backlash wider than the spring's ``alpha_max``, naming ``gearbox.backlash_deg``
        and the bound.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", ["friction.tau_s_Nm=0.03", "load.J_L=0.01"])
    >>> m = actuator_model(cfg)
    >>> type(m.friction).__name__, m.state_names
    ('StribeckFriction', ('delta', 'omega', 'q', 'q_dot'))
    """
    config = as_config(config)
    spring = spring if spring is not None else plant_profile(config)
    load = config.load
    if output is None:
        output = "load" if load.on else "fixed"
    if output not in ("fixed", "imposed", "load"):
        raise ConfigError("output", f"unknown output side {output!r}", "fixed, imposed, load",
                          "argument")  # fmt: skip
    if output == "load" and not load.on:
        raise ConfigError("load.J_L", "a load needs a finite inertia, got inf",
                          "0 < J_L < inf kg m^2", config.origin("load.J_L"))  # fmt: skip
    model = ActuatorModel.paper(config.actuator, spring,
                                output="imposed" if output == "imposed" else "fixed")  # fmt: skip
    check_hardware(config)
    if config.drive.on:
        m, d = config.motor, config.drive
        model = model.replace(drive=CurrentLoopDrive(
            R_w=m.R_w, L=m.L, k_e=config.actuator.g_m, V_bus=m.V_bus, rate_hz=d.rate_hz,
            bandwidth_hz=d.bandwidth_hz, current_limit_A=d.current_limit_A))  # fmt: skip
    elif config.drive.current_limit_A < math.inf:
        model = model.replace(
            drive=IdealCurrentSource(current_limit_A=config.drive.current_limit_A)
        )
    f = config.friction
    if f.on:
        model = model.replace(friction=StribeckFriction(
            R_m=config.actuator.R_m, tau_c=f.tau_c_Nm, tau_s=f.tau_s_Nm, w_s=f.w_s_rad_s,
            w_eps=f.w_eps_rad_s))  # fmt: skip
    g = config.gearbox
    if g.on:
        reach = math.degrees(min(spring.alpha_max, -spring.alpha_min))
        if g.backlash_deg > reach:
            key = "gearbox.backlash_deg"
            raise ConfigError(key, f"{g.backlash_deg:g} deg is wider than the spring's alpha_max "
                              f"= {reach:.6g} deg", f"0 <= backlash_deg <= {reach:.6g} deg",
                              config.origin(key))  # fmt: skip
        model = model.replace(gearbox=Gearbox(n=config.actuator.n, efficiency=g.efficiency,
                                              w_eps=g.efficiency_w_eps_rad_s,
                                              backlash=g.backlash))  # fmt: skip
    if output == "load":
        model = model.replace(output=Load(J_L=load.J_L, b_L=load.b_L, k_env=load.k_env,
                                          tau_d=load.tau_d_Nm))  # fmt: skip
    if config.sensors.on:
        model = model.replace(sensors=sensors_from_config(config, spring))
    return model


EXTENSION_SECTIONS = ("drive", "friction", "load", "sensors", "gearbox", "plant")
"""Config sections of the components beyond the paper's plant (each has an ``on`` property)."""


def extensions(config: Config | str | Path) -> dict[str, dict]:
    """The components beyond the paper's plant that a config turns on, with their settings, and
    the controller's sampling when it is sampled (``{}``: the paper's plant, continuous control).

    Examples
    --------
    >>> from nsea_control import load_config
    >>> extensions(load_config("paper_sim"))
    {}
    >>> sorted(extensions(load_config("paper_sim", ["drive.kind='current_loop'"])))
    ['drive']
    """
    config = as_config(config)
    out: dict[str, dict] = {}
    for name in EXTENSION_SECTIONS:
        section = getattr(config, name)
        if section.on:
            out[name] = section.to_dict()
    c = config.controller
    if c.sampled:
        out["controller"] = {"sampled": True, "rate_hz": c.rate_hz, "design": c.design,
                             "derivative_filter_hz": c.derivative_filter_hz}  # fmt: skip
    return out


def extensions_text(config: Config | str | Path) -> str:
    """One line naming what :func:`extensions` turns on, for tables and reports.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> extensions_text(load_config("paper_sim", ["sensors.motor_cpr=4096"]))
    'extensions on: encoders 4096/0 counts/rev'
    """
    ext = extensions(config)
    if not ext:
        return "paper's plant (ideal current source, viscous friction, fixed output, exact " \
            "sensing), continuous controller"  # fmt: skip
    parts = []
    for name, f in ext.items():
        if name == "controller":
            parts.append(f"sampled controller at {f['rate_hz']:g} Hz ({f['design']} design)")
        elif name == "drive":
            parts.append(f"current loop at {f['rate_hz']:g} Hz, {f['bandwidth_hz']:g} Hz "
                         f"bandwidth, limit {f['current_limit_A']:g} A")  # fmt: skip
        elif name == "sensors":
            what = [f"encoders {f['motor_cpr']}/{f['output_cpr']} counts/rev"]
            if f["torque_noise_Nm"]:
                what.append(f"torque noise {f['torque_noise_Nm']:g} Nm")
            if f["delay_samples"]:
                what.append(f"delay {f['delay_samples']} samples")
            if f.get("torque_offset_Nm") or f.get("deflection_offset_rad"):
                what.append(f"offsets {f.get('torque_offset_Nm', 0.0):g} Nm, "
                            f"{f.get('deflection_offset_rad', 0.0):g} rad")  # fmt: skip
            parts.append(", ".join(what))
        elif name == "gearbox":
            parts.append(f"gearbox efficiency {f['efficiency']:g}, backlash "
                         f"{f['backlash_deg']:g} deg")  # fmt: skip
        elif name == "friction":
            parts.append(f"Coulomb/Stribeck friction (tau_s {f['tau_s_Nm']:g} Nm)")
        elif name == "load":
            parts.append(f"load (J_L {f['J_L']:g} kg m^2)")
        elif name == "plant":
            parts.append(f"plant spring {f['profile']} (model mismatch)")
        else:
            parts.append(name)
    return "extensions on: " + ", ".join(parts)


ALPHA_RESOLUTION = 20
"""The encoders must resolve the deflection range: a deflection step of at most
``alpha_max / ALPHA_RESOLUTION``."""


def sensors_from_config(config: Config | str | Path, spring: Profile | None = None) -> Sensors:
    """The ``[sensors]`` section as a :class:`~nsea_control.model.Sensors` component, checked
    against the actuator it reads.

    Refused (one :class:`ConfigError` naming the field and the bound): encoders whose deflection
    step ``2 pi/(n motor_cpr) + 2 pi/output_cpr`` exceeds ``alpha_max / 20`` of the plant's
    spring (the message names the coarser encoder and the fewest counts that would do), and
    torque noise, a torque offset or a delay with a continuous controller
    (``controller.sampled = false``).

    Parameters
    ----------
    config : Config, or a config path or shipped name
    spring : Profile, optional
        The plant's spring (its ``alpha_max`` bounds the encoders); default
        ``profile_from_config(config)``.

    Returns
    -------
    Sensors

    Examples
    --------
    >>> from nsea_control import load_config
    >>> cfg = load_config("paper_sim", ["sensors.motor_cpr=4096", "sensors.output_cpr=16384"])
    >>> sensors_from_config(cfg).alpha_quantum(43.0) < 1e-3
    True
    >>> sensors_from_config(load_config("paper_sim", ["sensors.motor_cpr=2"]))
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    nsea_control.exceptions.ConfigError: --set: sensors.motor_cpr: ...(allowed: motor_cpr >= 17 ...)
    """
    config = as_config(config)
    spring = spring if spring is not None else profile_from_config(config)
    sp, n = config.sensors, config.actuator.n
    sensors = Sensors(motor_cpr=sp.motor_cpr, output_cpr=sp.output_cpr,
                      torque_noise=sp.torque_noise_Nm, noise_seed=sp.noise_seed,
                      delay_samples=sp.delay_samples, torque_offset=sp.torque_offset_Nm,
                      alpha_offset=sp.deflection_offset_rad)  # fmt: skip
    budget = spring.alpha_max / ALPHA_RESOLUTION
    step = sensors.alpha_quantum(n)
    if step > budget:
        motor = 2.0 * math.pi / (n * sp.motor_cpr) if sp.motor_cpr else 0.0
        out = step - motor
        name, other = ("motor_cpr", "output_cpr") if motor >= out else ("output_cpr", "motor_cpr")
        rest = budget - (out if name == "motor_cpr" else motor)
        scale = n if name == "motor_cpr" else 1.0
        if rest > 0:
            allowed = (f"{name} >= {math.ceil(2.0 * math.pi / (scale * rest))} with {other} = "
                       f"{getattr(sp, other)}")  # fmt: skip
        else:  # the other encoder is too coarse alone: each gets half the budget
            m_min = math.ceil(4.0 * math.pi / (n * budget))
            o_min = math.ceil(4.0 * math.pi / budget)
            allowed = f"motor_cpr >= {m_min} and output_cpr >= {o_min}"
        key = f"sensors.{name}"
        raise ConfigError(key, f"{getattr(sp, name)} counts/rev cannot resolve the deflection "
                          f"range: a deflection step of {step:.3g} rad (2 pi/(n motor_cpr) + "
                          f"2 pi/output_cpr) is above alpha_max/{ALPHA_RESOLUTION} = "
                          f"{budget:.3g} rad", allowed, config.origin(key))  # fmt: skip
    if sensors.sampled_only and not config.controller.sampled:
        name = ("torque_noise_Nm" if sp.torque_noise_Nm > 0 else "delay_samples"
                if sp.delay_samples else "torque_offset_Nm")  # fmt: skip
        key = f"sensors.{name}"
        raise ConfigError(key, f"{getattr(sp, name):g} acts at controller samples, but the "
                          "controller is continuous", "controller.sampled = true",
                          config.origin(key))  # fmt: skip
    return sensors


def design_bandwidth_hz(config: Config | str | Path, k=None) -> np.ndarray:
    """-3 dB bandwidth [Hz] of the continuous LQR torque loop of eq 8 at stiffnesses ``k``
    [Nm/rad] (default the schedule's stiffest point, ``schedule.k_max``).

    The loop ``tau/tau_ref = b N_FF / (s^2 + (c + b N2) s + (a + b N1))`` is second order, so
    its bandwidth is closed form: ``w_n sqrt(1 - 2 z^2 + sqrt((1 - 2 z^2)^2 + 1))``.

    Examples
    --------
    >>> from nsea_control import load_config
    >>> round(float(design_bandwidth_hz(load_config("paper_sim"))[0]), 2)
    16.94
    """
    config = as_config(config)
    k = np.atleast_1d(np.asarray(config.schedule.k_max if k is None else k, dtype=float))
    sweep = lqr_sweep(config, k=k)
    a, c, b = linear_coefficients(config.actuator, sweep.k, input=sweep.input)
    wn2 = a + b * sweep.N1
    two_zw = c + b * sweep.N2
    x = 1.0 - 2.0 * (two_zw * two_zw / (4.0 * wn2))
    return np.sqrt(wn2 * (x + np.sqrt(x * x + 1.0))) / (2.0 * np.pi)


def check_controller_rate(config: Config) -> None:
    """Refuse a sampled controller slower than twice the loop's bandwidth (at the schedule's
    stiffest point, where the loop is fastest): the sampled loop would not be the designed one.
    One :class:`ConfigError` naming ``controller.rate_hz`` and the bound."""
    c = config.controller
    f_bw = float(design_bandwidth_hz(config)[0])
    if c.rate_hz < 2.0 * f_bw:
        key = "controller.rate_hz"
        raise ConfigError(key, f"{c.rate_hz:g} Hz is below twice the torque loop's bandwidth "
                          f"({f_bw:.4g} Hz at the stiffest grid point k = "
                          f"{config.schedule.k_max:g} Nm/rad)", f"rate_hz >= {2 * f_bw:.4g} Hz",
                          config.origin(key))  # fmt: skip


def _finish(config: Config, law: Controller, sampled: bool | None) -> Controller:
    c = config.controller
    law = law.with_options(current_limit_A=c.current_limit_A)
    if c.sampled if sampled is None else sampled:
        check_controller_rate(config)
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


EXACT_TABLE_POINTS = 4097
"""Entries of the table that stands for the ``"exact"`` law of a discrete design (its gains
have no closed form): linear interpolation of the exact gains, worst error about 1e-7."""


def discrete_scheduled_controller(
    config: Config | str | Path,
    *,
    law: str | None = None,
    design: DiscreteScheduleDesign | None = None,
    profile: Profile | None = None,
    rate_estimate: str = "sensed",
    name: str = "gs_d",
) -> Controller:
    """The gain-scheduled LQR of a config's sampled-data design, sampled at its rate.

    A :class:`~nsea_control.controllers.GainScheduledLQR` whose ``N1`` and ``N2`` laws are the
    fitted ``N1d(k)``, ``N2d(k)`` and whose feed-forward is scheduled with ``N1`` by eq 9
    (``N_FF_offset``), wrapped in :class:`~nsea_control.controllers.Sampled` at the design's
    rate (zero-order hold). The design feeds back the sampled state ``[tau, tau_dot]``, so the
    torque rate is read at each sample (``rate_estimate="sensed"``: ``k_hat alpha_dot``);
    ``"difference"`` uses the filtered torque difference of ``[controller]
    derivative_filter_hz`` instead, which the design does not account for.

    The design with one sample of computation delay (``[controller] delay_samples = 1``) is not
    simulated: its law needs the held command as a state (``- N_ud u_(j-1)``) and the command
    applied one sample late, which the simulator core does not have; it is refused, not
    approximated.

    Parameters
    ----------
    config : Config, or a config path or shipped name
        Actuator, weights, grid, ``[controller]`` rate, design, schedule law and current limit.
    law : {"exact", "fit", "lut"}, optional
        How the gains are evaluated; default ``[controller] schedule``. ``"fit"``: the
        ``[schedule] fit`` law of every gain; ``"lut"``: its ``lut_points`` table; ``"exact"``:
        a table of :data:`EXACT_TABLE_POINTS` exact gains (no closed form exists).
    design : DiscreteScheduleDesign, optional
        Default :func:`discrete_schedule_design` of the config (its law ``[schedule] fit``).
    profile : Profile, optional
        The controller's model of the spring; default ``profile_from_config(config)``.
    rate_estimate : {"sensed", "difference"}
        Torque-rate estimate at the samples (see above).
    name : str
        Label.

    Returns
    -------
    Sampled

    Examples
    --------
    >>> ctrl = discrete_scheduled_controller("paper_sim", law="lut")
    >>> ctrl.rate_hz, ctrl.law.law, round(float(ctrl.N1_at(30.0)), 2)  # N1d, not N1 = 4.05
    (200.0, 'lut', 3.43)
    """
    from .design.discrete import fit_discrete_gain

    config = as_config(config)
    law = law or config.controller.schedule
    _refuse_law(law)
    if design is None:
        _refuse_delayed(config)
        design = discrete_schedule_design(config, form=None if law == "fit" else "lut",
                                          every_law=False)  # fmt: skip
    if design.sweep.delay:
        raise ConfigError("design", "has one sample of delay, which the simulator cannot run",
                          "a design without delay", "argument")  # fmt: skip
    fits = design.fits
    if law == "exact":
        fits = {g: fit_discrete_gain(design.sweep, g, "lut", lut_points=EXACT_TABLE_POINTS)
                for g in ("N1d", "N2d")}  # fmt: skip
    elif law == "lut" and fits["N1d"].form != "lut":
        lut_points = config.schedule.lut_points
        fits = {g: design.laws[g].get("lut")
                or fit_discrete_gain(design.sweep, g, "lut", lut_points=lut_points)
                for g in ("N1d", "N2d")}  # fmt: skip
    ctrl = GainScheduledLQR(
        name=name,
        profile=profile if profile is not None else profile_from_config(config),
        N1=fits["N1d"],
        N_FF=float(design.sweep.N_FFd[0]),
        schedule=fits["N2d"],
        law=law,
        N_FF_offset=design.N_FF_offset,
        current_limit_A=config.controller.current_limit_A,
    )
    return ctrl.sampled_at(design.sweep.rate_hz, config.controller.derivative_filter_hz,
                           rate_estimate=rate_estimate)  # fmt: skip


def _refuse_law(law: str) -> None:
    if law not in ("exact", "fit", "lut"):
        raise ConfigError("law", f"unknown schedule law {law!r}", "exact, fit, lut", "argument")


def _refuse_delayed(config: Config) -> None:
    if config.controller.delay_samples:
        raise ConfigError(
            "controller.delay_samples",
            "1: the delayed discrete design is exported (nsea gains --discrete) but not "
            "simulated: its law needs the held command as a state and the command applied one "
            "sample late, which the simulator core does not have",
            "0 for a simulated discrete controller",
            config.origin("controller.delay_samples"),
        )


def check_discrete_controller(config: Config | str | Path, *, law: str | None = None) -> None:
    """Raise what :func:`discrete_scheduled_controller` would refuse for ``config`` (the
    delayed design, a rate at or below the pathological one, gains that change sign, the
    ``"exact"`` fit), in a few milliseconds, without designing or fitting: a study that builds
    the controller last checks it first.

    Parameters
    ----------
    config : Config, or a config path or shipped name
    law : {"exact", "fit", "lut"}, optional
        Default ``[controller] schedule``.
    """
    config = as_config(config)
    law = law or config.controller.schedule
    _refuse_law(law)
    _refuse_delayed(config)
    _refuse_discrete_design(config, float(config.controller.rate_hz), discrete_method(config),
                            False, None if law == "fit" else "lut")  # fmt: skip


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
