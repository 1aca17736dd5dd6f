"""A package's public names, each imported from its module on first use (PEP 562).

A package whose ``__init__`` would import every module up front makes anything that
needs one light module of it (the command line's unit choices, the tracker's time
base) pay for numpy, pandas, the fits and the figure. Such a package lists where
each name lives and hands its lookups to :func:`lazy_names`.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping

__all__ = ["lazy_names"]


def lazy_names(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package whose names load on first use.

    Args:
        package: The package's ``__name__``.
        homes: Public name (each of the package's ``__all__``) → the submodule it is
            defined in (``"track"`` for ``package.track``).

    Returns:
        The two module functions; a name once loaded is kept in the package.
    """

    def __getattr__(name: str) -> object:
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{home}"), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *homes})

    return __getattr__, __dir__
