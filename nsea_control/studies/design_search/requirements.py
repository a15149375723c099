"""Requirements files: a config plus ``[requirements]``, by path or shipped name."""

from __future__ import annotations

import importlib.resources
from collections.abc import Iterable
from pathlib import Path

from ...config import load_config
from ...exceptions import ConfigError
from ...params import Config

__all__ = ["load_requirements", "shipped_requirements"]


def shipped_requirements() -> dict[str, Path]:
    """Names and paths of the requirements files shipped with the package
    (``configs/requirements/*.toml``), sorted by name.

    Examples
    --------
    >>> "prototype" in shipped_requirements()
    True
    """
    root = importlib.resources.files("nsea_control.configs") / "requirements"
    found = {Path(str(p)).stem: Path(str(p)) for p in root.iterdir() if str(p).endswith(".toml")}
    return dict(sorted(found.items()))


def load_requirements(path_or_name: str | Path, overrides: Iterable[str] | str = ()) -> Config:
    """Load a requirements file (a ``.toml`` path or a shipped name) as a validated config.

    Parameters
    ----------
    path_or_name : str or Path
        A config file with a ``[requirements]`` section, or a name of
        :func:`shipped_requirements` (``"prototype"``).
    overrides : iterable of str
        ``section.key=value`` items, validated like the file.

    Returns
    -------
    Config
        With ``requirements`` set.

    Raises
    ------
    ConfigError
        For what :func:`~nsea_control.config.load_config` refuses, an unknown name, or a
        config without ``[requirements]``.

    Examples
    --------
    >>> load_requirements("prototype").requirements.torque_range_Nm
    10.0
    """
    shipped = shipped_requirements()
    path = Path(path_or_name)
    if not path.is_file() and str(path_or_name) in shipped:
        path = shipped[str(path_or_name)]
    elif not path.exists():
        raise ConfigError(str(path_or_name) or "''", "no such requirements file or shipped "
                          "requirements", "a path to a .toml file with [requirements], or one "
                          "of " + ", ".join(shipped))  # fmt: skip
    config = load_config(path, overrides=overrides)
    if config.requirements is None:
        raise ConfigError("requirements", "the config has no [requirements] section",
                          "a config with [requirements] (keys: `nsea config --fields`), e.g. "
                          + shipped["prototype"].as_posix(), config.source)  # fmt: skip
    return config
