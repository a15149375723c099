"""The one module that maps a :class:`~nsea_control.params.Config` to objects.

Numerics (profiles, the magnet element, the LQR design, ...) take plain parameters and objects
and never import :mod:`nsea_control.config` or this module; the factories here read a config's
sections and build those objects, and the commands, the report and the studies call them.
Every factory also takes the path or the shipped name of a config (resolved by
:func:`nsea_control.config.as_config`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .config import as_config
from .exceptions import ConfigError
from .params import Config
from .profile import PolynomialProfile, Profile, SinhProfile, TableProfile

if TYPE_CHECKING:  # pragma: no cover
    from .design.schedule import ScheduleDesign
    from .element import ElementProfile

__all__ = ["element_profile_from_config", "profile_from_config", "schedule_design"]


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
