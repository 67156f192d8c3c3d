"""Lazy package exports (PEP 562): a package imports its public names under ``if TYPE_CHECKING:``
(for type checkers and editors) and calls :func:`lazy_exports`; at run time a name's module is
imported the first time the name is used.

A public name may be the name of a submodule too (``hrc_envs.predict.train``, the function, in
the module ``hrc_envs.predict.train``): importing the submodule must not replace the function
on the package, as Python's import system would; :class:`_LazyPackage` keeps it.
"""

from __future__ import annotations

import ast
import importlib
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["lazy_exports"]


class _LazyPackage(types.ModuleType):
    _lazy_exports: dict[str, str]

    def __setattr__(self, name: str, value: Any) -> None:
        exports = self.__dict__.get("_lazy_exports", {})
        if (
            isinstance(value, types.ModuleType)
            and name in exports
            and value.__name__ == f"{self.__name__}.{name}"
        ):
            return  # the submodule's import: the public name stays what it exports
        super().__setattr__(name, value)


def _type_checking_imports(path: str) -> dict[str, str]:
    """Name -> module of the ``from <module> import <names>`` statements under the
    ``if TYPE_CHECKING:`` block of the module at ``path`` (read as source, not imported)."""
    tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    exports: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for statement in node.body:
                if isinstance(statement, ast.ImportFrom) and statement.module:
                    for alias in statement.names:
                        if alias.asname not in (None, alias.name):
                            raise ValueError(f"{path}: lazy exports cannot rename ({alias.name})")
                        exports[alias.name] = statement.module
    return exports


def lazy_exports(package: str) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``, whose public names are the ones its
    ``if TYPE_CHECKING:`` block imports (what type checkers and editors read, as
    scientific-python's lazy loader reads a stub); a name's module is imported on first use
    and the name cached in the package's namespace."""
    module = sys.modules[package]
    exports = _type_checking_imports(module.__file__ or "")
    module.__class__ = _LazyPackage
    module.__dict__["_lazy_exports"] = exports

    def __getattr__(name: str) -> Any:
        try:
            source = exports[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(source), name)
        module.__dict__[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(module)) | set(exports))

    return __getattr__, __dir__
