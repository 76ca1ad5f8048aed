"""Packages whose public names are imported when first used (PEP 562).

A package lists its names and the module of each; ``import package`` then costs nothing
beyond the package itself, and ``package.name`` (or ``from package import name``) imports
that module on first use. A command or a script thus loads only the modules it uses.
"""
from __future__ import annotations

import importlib

__all__ = ["lazy_exports"]


def lazy_exports(package: str, exports: dict[str, str]):
    """``(__getattr__, __dir__)`` for the package ``package`` whose public names ``exports``
    maps to their modules (relative to the package, e.g. ``".fe"``, or absolute); a name that
    maps to itself with a leading dot is a subpackage (``{"fe": ".fe"}``)."""
    def __getattr__(name: str):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        mod = importlib.import_module(module, package)
        return mod if module == f".{name}" else getattr(mod, name)

    def __dir__():
        return sorted(set(importlib.import_module(package).__dict__) | set(exports))

    return __getattr__, __dir__
