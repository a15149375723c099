"""``nsea config``: show a validated config (after ``--set``) and the meaning of every field.

Validating a config also reads the data files it names (a table profile's CSV, a vendor force
table): every named file must exist, and the ones the config uses must parse.
"""

from __future__ import annotations

import argparse

from ..config import dump_config, shipped_configs
from ..params import SECTIONS
from ._common import add_config_arguments, config_from_args

NAME = "config"
HELP = "print a validated config as TOML, list the shipped configs, or document every field"
DESCRIPTION = """\
Validate CONFIG (with --set overrides) and print it as TOML that nsea reads back. The data files
it names must exist, and the ones it uses (profile.csv of kind = "table", element.vendor_csv of
force_source = "vendor", plant.profile_csv of [plant] profile = "csv") are read and checked as
the commands would; an error names the file and its line. The spring profile is built and checked
as the commands build it (a polynomial must stiffen, a table must rise), except a magnet
element's, which `nsea element` computes."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser, default_out=None)
    parser.add_argument("--list", action="store_true", help="list the shipped configs and exit")
    parser.add_argument(
        "--fields",
        action="store_true",
        help="document every section and field (unit, allowed range) and exit",
    )


def run(args: argparse.Namespace) -> int:
    if args.list:
        for name, path in shipped_configs().items():
            print(f"{name:20s} {path}")
        return 0
    if args.fields:
        for section, summary, cls in field_reference():
            print(f"[{section}]  {summary}")
            for key, doc in cls.field_docs().items():
                print(f"  {key}: {doc}")
        return 0
    config = config_from_args(args)
    check_data_files(config)
    print(dump_config(config), end="")
    return 0


def field_reference() -> list[tuple[str, str, type]]:
    """``(section, summary line, parameter class)`` for every config section, in file order.

    ``nsea config --fields`` prints it; the documentation's config reference renders it
    (with :meth:`~nsea_control.params.ActuatorParams.field_table` of each class).
    """
    return [
        (section, cls.__doc__.splitlines()[0], cls) for section, (_attr, cls) in SECTIONS.items()
    ]


def check_data_files(config) -> None:
    """Every data file ``config`` names exists; those it uses parse (errors name file and line);
    the profile, unless a magnet element's, is built as the commands build it."""
    from pathlib import Path

    from ..exceptions import ConfigError

    named = [("profile.csv", config.profile.csv), ("plant.profile_csv", config.plant.profile_csv)]
    if config.element is not None:
        named.append(("element.vendor_csv", config.element.vendor_csv))
    for key, path in named:
        if path is not None and not Path(path).is_file():
            raise ConfigError(
                key,
                f"no such file: {path}",
                "an existing CSV file; relative paths resolve against the config file",
                config.origin(key),
            )
    if config.profile.kind != "element":  # cheap to build; an element is `nsea element`'s job
        from ..build import profile_from_config

        profile_from_config(config)
    if config.plant.profile == "csv":
        from ..build import plant_profile

        plant_profile(config)
    if config.element is not None and config.element.force_source == "vendor":
        from ..element import vendor_force_curve

        vendor_force_curve(config.element.vendor_csv)
