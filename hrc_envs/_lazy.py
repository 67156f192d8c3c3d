"""Lazy package exports (PEP 562): a package lists its public names and the modules that define
them; a name's module is imported the first time the name is used.

A public name may be the name of a submodule too (``hrc_envs.predict.train``, the function, in
the module ``hrc_envs.predict.train``): importing the submodule must not replace the function
on the package, as Python's import system would; :class:`_LazyPackage` keeps it.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable
from typing import Any

__all__ = ["lazy_exports"]


class _LazyPackage(types.ModuleType):
    _lazy_exports: dict[str, tuple[str, str]]

    def __setattr__(self, name: str, value: Any) -> None:
        exports = self.__dict__.get("_lazy_exports", {})
        if (
            isinstance(value, types.ModuleType)
            and name in exports
            and value.__name__ == f"{self.__name__}.{name}"
        ):
            return  # the submodule's import: the public name stays what it exports
        super().__setattr__(name, value)


def lazy_exports(
    package: str, exports: dict[str, tuple[str, str]]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package`` whose public names are ``exports``
    (name -> (module, attribute)); a loaded name is cached in the package's namespace."""
    module = sys.modules[package]
    module.__class__ = _LazyPackage
    module.__dict__["_lazy_exports"] = exports

    def __getattr__(name: str) -> Any:
        try:
            source, attribute = exports[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(source), attribute)
        module.__dict__[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(module)) | set(exports))

    return __getattr__, __dir__
