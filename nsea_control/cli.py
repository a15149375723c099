"""The ``nsea`` command line: ``nsea CMD [CONFIG] [--out DIR] [--set section.key=value ...]``.

Every command reads a config, writes ``summary.json`` + CSV + PNG (and ``manifest.json``) into
its output folder and prints a short table; it exits 0 on success and 2 with a one-line
``error: <file or --set or --flag>: <key>: <problem> (allowed: ...)`` for a user error (a bad
config value, a malformed file, an infeasible design), writing nothing in that case. The output
folder is published all at once (:class:`nsea_control._io.OutputDir`): interrupted (Ctrl-C,
exit 130) or terminated (SIGTERM, exit 143), a run leaves the earlier results as they were.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from ._io import Terminated, signals_raise
from ._version import __version__
from .exceptions import NseaError

__all__ = ["build_parser", "main"]

COMMANDS = (
    "gains",
    "element",
    "design_space",
    "design",
    "step",
    "bode",
    "transparency",
    "certify",
    "montecarlo",
    "codegen",
    "sil",
    "datasheet",
    "compare",
    "analyze",
    "report",
    "config_cmd",
)
"""Modules of :mod:`nsea_control.commands`, in the order ``nsea --help`` lists them."""


def command_name(module: str) -> str:
    """The command a module of :data:`COMMANDS` runs (its ``NAME``): ``design_space`` runs
    ``nsea design-space``, ``config_cmd`` runs ``nsea config``."""
    return "config" if module == "config_cmd" else module.replace("_", "-")


def _command_modules(modules=COMMANDS):
    return [importlib.import_module(f".commands.{name}", __package__) for name in modules]


_CHOICE = re.compile(r"argument (\S+): invalid choice: (.+?) \(choose from (.+)\)$")
_VALUE = re.compile(r"argument (\S+): invalid (\w+) value: (.+)$")
_ARG = re.compile(r"argument (\S+): (.+)$")
_KINDS = {"int": "an integer", "float": "a number"}


def _one_line(prog: str, message: str) -> str:
    """An argparse message in the form of every nsea error: ``--flag: value: problem (allowed)``."""
    see = f"see {prog} --help"
    if m := _CHOICE.match(message):
        return f"{m[1]}: {m[2]}: invalid choice (allowed: {m[3]})"
    if m := _VALUE.match(message):
        return f"{m[1]}: {m[3]}: not {_KINDS.get(m[2], m[2])} (allowed: {_KINDS.get(m[2], see)})"
    if m := _ARG.match(message):
        return f"{m[1]}: {m[2]} (allowed: {see})"
    return f"{prog}: {message} (allowed: {see})"


class _Parser(argparse.ArgumentParser):
    """Argument errors as one ``error: ...`` line and exit 2, like every other nsea error."""

    def error(self, message: str):
        print(f"error: {_one_line(self.prog, message)}", file=sys.stderr)
        raise SystemExit(2)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``nsea`` argument parser with every subcommand, or only ``command``'s (a name of
    :func:`command_name`: the other command modules are then not imported, which is what
    running one command needs)."""
    parser = _Parser(
        prog="nsea",
        description="nsea-control: design and verify gain-scheduled torque control of progressive "
        "(magnet-based) series-elastic actuators.",
        epilog="Configs: a .toml path or a shipped name (`nsea config --list`); fields and ranges: "
        "`nsea config --fields`. Exit status: 0 success, 2 user error.",
    )
    parser.add_argument("--version", action="version", version=f"nsea-control {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    modules = COMMANDS if command is None else [m for m in COMMANDS if command_name(m) == command]
    for module in _command_modules(modules):
        p = sub.add_parser(
            module.NAME,
            help=module.HELP,
            description=module.DESCRIPTION,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _headless() -> None:
    """Draw with Agg (files only, no display), without importing matplotlib (half a second)
    for a command that may not draw, or draws in a second process (``analyze``): matplotlib
    reads ``MPLBACKEND`` when it is first imported; one already imported is switched."""
    import os

    if "matplotlib" in sys.modules:
        import matplotlib

        matplotlib.use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"


def main(argv: list[str] | None = None) -> int:
    """Run the ``nsea`` command line; returns the exit status. A SIGINT or SIGTERM at any point
    of it, the installing and restoring of its handlers included, is status 130 / 143."""
    try:
        with signals_raise():
            argv = sys.argv[1:] if argv is None else list(argv)
            known = {command_name(m) for m in COMMANDS}
            args = build_parser(argv[0] if argv and argv[0] in known else None).parse_args(argv)
            _headless()
            return int(args._run(args))
    except NseaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("terminated", file=sys.stderr)
        return 143


def entry() -> None:
    """The ``nsea`` executable: :func:`main`, then exit with its status. SIGINT and SIGTERM are
    ignored outside :func:`main`'s run, so that one arriving after the run has finished (while
    the interpreter shuts down) cannot turn a completed run into a traceback and a death by
    signal; inside the run they raise and end it with status 130 / 143."""
    import signal

    for name in ("SIGINT", "SIGTERM"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    _exit(main())


def _exit(status: int) -> None:
    """End the process with ``status``: the output streams flushed and the exit handlers run
    (those of nsea, multiprocessing, numba, ...), then no teardown of every loaded module, which
    is half a second after a report (matplotlib, scipy, numba and python-control) and writes
    nothing: every file of a run is closed when :func:`main` returns."""
    import atexit
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (nsea ... | head): nothing more to say
            pass
    atexit._run_exitfuncs()
    os._exit(status)


if __name__ == "__main__":  # pragma: no cover
    entry()
