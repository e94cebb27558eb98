"""Names of a package imported on first use (PEP 562), for its ``__getattr__`` / ``__dir__``."""

from __future__ import annotations

import importlib


def lazy_attributes(namespace: dict, where: dict, extra: tuple = ()):
    """(``__getattr__``, ``__dir__``) of the package whose globals are ``namespace``: a name
    of ``where`` (name -> module relative to the package) is imported on first use and kept;
    ``extra`` names are listed by ``__dir__`` too."""
    package = namespace["__name__"]

    def __getattr__(name):
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where[name], package), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(where) | set(extra))

    return __getattr__, __dir__
