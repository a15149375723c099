"""``nsea config``: show a validated config (after ``--set``) and the meaning of every field."""

from __future__ import annotations

import argparse

from ..config import dump_config, shipped_configs
from ..params import SECTIONS
from ._common import add_config_arguments, config_from_args

NAME = "config"
HELP = "print a validated config as TOML, list the shipped configs, or document every field"
DESCRIPTION = "Validate CONFIG (with --set overrides) and print it as TOML that nsea reads back."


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
        for section, (_attr, cls) in SECTIONS.items():
            print(f"[{section}]  {cls.__doc__.splitlines()[0]}")
            for key, doc in cls.field_docs().items():
                print(f"  {key}: {doc}")
        return 0
    print(dump_config(config_from_args(args)), end="")
    return 0
