"""Lazy re-exports of a package (PEP 562): a name's module is imported on first use.

A package whose modules need python-control, scipy or numba re-exports their names through
:func:`lazy_exports`, so that importing the package (or one light module of it, such as the
names the command line offers as choices) does not import them all: ``nsea --help`` would
otherwise pay seconds of imports for parsers that use none of them.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package`` for its lazy re-exports.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping of str to str
        Public name -> the module of the package (relative, without the leading dot) that
        defines it.

    Returns
    -------
    getattr, dir : callable
        Assign them to the package's ``__getattr__`` and ``__dir__``. A resolved name is
        stored in the package's namespace, so that its module is looked up once.

    Examples
    --------
    >>> import nsea_control.design as design
    >>> design.lqr_sweep.__module__
    'nsea_control.design.lqr'
    """

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *exports})

    return __getattr__, __dir__
