"""Config files (TOML) to and from :class:`~nsea_control.params.Config`.

A config is named by path or by the name of a shipped config (``paper_sim``). Unknown sections
and keys are rejected, every value is range-checked by :mod:`nsea_control.params`, and
``overrides`` (the CLI's ``--set section.key=value``) go through the same checks. Errors are
:class:`~nsea_control.exceptions.ConfigError` with the file, the dotted key and the allowed range.
No physics here.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import importlib.resources
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .exceptions import ConfigError
from .params import SECTIONS, Config, check_hardware

__all__ = ["as_config", "dump_config", "load_config", "parse_override", "shipped_configs"]

_PATH_FIELDS = {("profile", "csv"), ("element", "vendor_csv"), ("plant", "profile_csv")}


def shipped_configs() -> dict[str, Path]:
    """Names and paths of the configs shipped with the package.

    Returns
    -------
    dict of str to Path
        ``{"paper_sim": Path(".../paper_sim.toml"), ...}``, sorted by name.
    """
    root = importlib.resources.files("nsea_control.configs")
    found = {Path(str(p)).stem: Path(str(p)) for p in root.iterdir() if str(p).endswith(".toml")}
    return dict(sorted(found.items()))


def _resolve(path_or_name: str | Path) -> Path:
    if not isinstance(path_or_name, str | Path):
        raise ConfigError(
            "config",
            f"expected a .toml path or a shipped config name, got {type(path_or_name).__name__}",
            "str or Path",
            "argument",
        )
    path = Path(path_or_name)
    if path.is_file():
        return path
    shipped = shipped_configs()
    if str(path_or_name) in shipped:
        return shipped[str(path_or_name)]
    if not str(path_or_name).strip():  # Path("") is the working folder
        what = "is empty, not a config file"
    elif path.is_dir():
        what = "is a folder, not a config file"
    else:
        what = "no such config file"
    raise ConfigError(
        str(path_or_name) if str(path_or_name).strip() else repr(str(path_or_name)),
        what + " or shipped config" + _suggest(str(path_or_name), shipped),
        "a path to a .toml file or one of " + ", ".join(shipped),
    )


def _suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _section_fields(path: str) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(SECTIONS[path][1]) if f.metadata}


def _flatten_sections(raw: dict[str, Any], prefix: str = "") -> dict[str, dict[str, Any]]:
    """Map nested TOML tables onto section paths, rejecting anything unknown."""
    out: dict[str, dict[str, Any]] = {}
    for key, value in raw.items():
        path = f"{prefix}{key}"
        if path in SECTIONS:
            if not isinstance(value, dict):
                raise ConfigError(path, "must be a [section] table", f"[{path}]")
            out[path] = value
        elif isinstance(value, dict) and any(s.startswith(path + ".") for s in SECTIONS):
            out.update(_flatten_sections(value, prefix=path + "."))
        else:
            known = sorted({s.split(".")[0] if not prefix else s for s in SECTIONS})
            raise ConfigError(
                path,
                "unknown section or key" + _suggest(path, SECTIONS),
                "sections " + ", ".join(f"[{s}]" for s in known),
            )
    return out


def parse_override(text: str) -> tuple[str, str, Any]:
    """Parse one ``--set`` item ``section.key=value`` into (section, key, value).

    The value is read as a TOML value (``0.1``, ``[[1, 0], [0, 1e-4]]``, ``true``, ``"log"``);
    anything that is not valid TOML is taken as a bare string (``spacing=log``).

    Examples
    --------
    >>> parse_override("lqr.R=0.1")
    ('lqr', 'R', 0.1)
    >>> parse_override("experiments.step.duration_s=1")
    ('experiments.step', 'duration_s', 1)
    """
    if "=" not in text:
        raise ConfigError(text, "expected section.key=value", "e.g. --set lqr.R=0.1", "--set")
    dotted, _, value_text = text.partition("=")
    dotted = dotted.strip()
    section, _, key = dotted.rpartition(".")
    if dotted in SECTIONS:  # a whole section given a value: the key is missing
        fields = _section_fields(dotted)
        raise ConfigError(dotted, "is a section, not a key: the key is missing",
                          f"{dotted}.KEY=value, KEY one of " + ", ".join(fields),
                          "--set")  # fmt: skip
    if section not in SECTIONS:
        raise ConfigError(
            dotted,
            "unknown section" + _suggest(section, SECTIONS),
            "sections " + ", ".join(SECTIONS),
            "--set",
        )
    fields = _section_fields(section)
    if key not in fields:
        raise ConfigError(
            dotted,
            "unknown key" + _suggest(key, fields),
            f"keys of [{section}]: " + ", ".join(fields),
            "--set",
        )
    try:
        value = tomllib.loads(f"v = {value_text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = value_text.strip()
    return section, key, value


def _build(sections: dict[str, dict[str, Any]], base_dir: Path, source: str, name: str) -> Config:
    kwargs: dict[str, Any] = {}
    for path, table in sections.items():
        attr, cls = SECTIONS[path]
        fields = _section_fields(path)
        for key in table:
            if key not in fields:
                raise ConfigError(
                    f"{path}.{key}",
                    "unknown key" + _suggest(key, fields),
                    f"keys of [{path}]: " + ", ".join(fields),
                )
        values = dict(table)
        for key in values:
            if (path, key) in _PATH_FIELDS and isinstance(values[key], str):
                p = Path(values[key])
                values[key] = str(p if p.is_absolute() else (base_dir / p).resolve())
        kwargs[attr] = cls(**values)
    return Config(**kwargs, source=source, name=name)


def _override_items(overrides: Iterable[str] | str) -> tuple[str, ...]:
    """``overrides`` as a tuple of strings; one string is one item (never split into letters)."""
    if isinstance(overrides, str):
        return (overrides,)
    try:
        items = tuple(overrides)
    except TypeError:
        raise ConfigError(
            "overrides",
            f"expected a list of 'section.key=value' strings, got {type(overrides).__name__}",
            "a list of strings, e.g. ['lqr.R=0.1']",
            "argument",
        ) from None
    for item in items:
        if not isinstance(item, str):
            raise ConfigError(
                "overrides",
                f"expected 'section.key=value' strings, got {item!r}",
                "a list of strings, e.g. ['lqr.R=0.1']",
                "argument",
            )
    return items


def _check_files(config: Config) -> None:
    """The data files a config uses must exist (named by the config field that names them)."""
    used = []
    if config.profile.kind == "table" and config.profile.csv:
        used.append(("profile.csv", config.profile.csv))
    if config.plant.profile == "csv" and config.plant.profile_csv:
        used.append(("plant.profile_csv", config.plant.profile_csv))
    element = config.element
    if element is not None and element.force_source == "vendor" and element.vendor_csv:
        used.append(("element.vendor_csv", element.vendor_csv))
    for key, path in used:
        if not Path(path).is_file():
            what = "is a folder" if Path(path).is_dir() else "no such file"
            raise ConfigError(
                key,
                f"{what}: {path}",
                "an existing CSV file; relative paths resolve against the config file",
                config.origin(key),
            )


def _valid(sections: dict, path: Path, source: str) -> bool:
    """Whether the file's own sections pass every check (then a failure with the overrides is
    theirs: a cross-field check may name a key that --set did not change)."""
    try:
        _build(sections, path.parent, source, path.stem)
    except ConfigError:
        return False
    return True


def load_config(
    path_or_name: str | Path | None = None, overrides: Iterable[str] | str = ()
) -> Config:
    """Load and validate a config.

    Parameters
    ----------
    path_or_name : str or Path, optional
        A ``.toml`` path, or the name of a shipped config (see :func:`shipped_configs`).
        ``None`` gives the shipped ``paper_sim``.
    overrides : iterable of str, or str
        ``section.key=value`` items applied on top of the file, validated the same way; a
        single string is one item.

    Returns
    -------
    Config
        The validated configuration, in SI units.

    Raises
    ------
    ConfigError
        For a missing file, invalid TOML, an unknown section or key, or a value out of range;
        the message names the file, the dotted key and the allowed range. Also for a data
        file the config uses (``profile.csv`` of a table profile, ``element.vendor_csv`` of a
        vendor force table, ``plant.profile_csv`` of a measured plant spring) that does not
        exist. A UTF-8 byte-order mark is accepted.

    Examples
    --------
    >>> cfg = load_config("paper_sim", overrides=["lqr.R=0.1"])
    >>> cfg.lqr.R, cfg.actuator.n
    (0.1, 43.0)
    """
    overrides = _override_items(overrides)
    path = _resolve("paper_sim" if path_or_name is None else path_or_name)
    source = str(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8-sig"))  # -sig: a BOM is accepted
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(
            "", f"invalid TOML: {exc}", "TOML as `nsea config` prints it", source
        ) from None
    except OSError as exc:
        raise ConfigError(
            "", f"cannot read: {exc.strerror or exc}", "a readable file", source
        ) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            "", f"cannot read: not UTF-8 text ({exc.reason} at byte {exc.start})", "UTF-8", source
        ) from None
    try:
        sections = _flatten_sections(raw)
    except ConfigError as exc:
        raise exc.with_source(source) from None
    overridden = set()
    from_file = copy.deepcopy(sections)
    for item in overrides:
        section, key, value = parse_override(item)
        if (section, key) in _PATH_FIELDS and isinstance(value, str):
            value = str(Path(value).resolve())  # a path typed on the command line is cwd-relative
        sections.setdefault(section, {})[key] = value
        overridden.add(f"{section}.{key}")
    # what later errors and summaries name as the config: the file and what --set changed in it
    origin = f"{source} (with --set {', '.join(overrides)})" if overrides else source
    try:
        config = _build(sections, path.parent, origin, path.stem)
    except ConfigError as exc:
        field_key = exc.key.split("[")[0]
        by_set = field_key in overridden or (overrides and _valid(from_file, path, source))
        raise exc.with_source("--set" if by_set else source) from None
    config = dataclasses.replace(config, file=source, overrides=overrides)
    _check_files(config)
    check_hardware(config)
    return config


def as_config(config: Config | str | Path) -> Config:
    """``config`` itself, or the config a path or shipped name refers to (see :func:`load_config`).

    Lets every public function take ``"paper_sim"`` where it takes a :class:`Config`.

    Examples
    --------
    >>> as_config("paper_sim").name
    'paper_sim'
    """
    if isinstance(config, Config):
        return config
    if isinstance(config, str | Path):
        return load_config(config)
    raise ConfigError(
        "config",
        f"expected a Config, a .toml path or a shipped config name, got {type(config).__name__}",
        "Config, str or Path",
        "argument",
    )


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float) and value == float("inf"):
        return "inf"
    return repr(value)


def dump_config(config: Config) -> str:
    """Render a config as TOML text that :func:`load_config` reads back to an equal config.

    Parameters
    ----------
    config : Config
        The config to render; sections that are absent (``None``) are left out.

    Returns
    -------
    str
        TOML text, one ``key = value`` a line, with a comment naming the config's source.
    """
    lines: list[str] = [f"# nsea-control config (from {config.source})"]
    for path, (attr, _cls) in SECTIONS.items():
        section = getattr(config, attr)
        if section is None:
            continue
        lines += ["", f"[{path}]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in section.to_dict().items()]
    return "\n".join(lines) + "\n"
