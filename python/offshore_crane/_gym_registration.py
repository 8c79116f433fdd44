"""Registers ``offshore_crane/ShipCrane-v0`` with Gymnasium without importing it.

Gymnasium 1.x has no plugin entry points: an environment exists for ``gymnasium.make`` once
something has called ``gymnasium.register``. Importing Gymnasium to do that at ``import
offshore_crane`` costs about 40 ms and 12 MB of memory in every interpreter that has it
installed, whether it uses the environments or not (a Dask worker, a 3 h metrics-only run). So
the registration happens when Gymnasium is imported: at once if it already is, otherwise by
a finder on ``sys.meta_path`` that lets the normal import of ``gymnasium`` run and registers
right after it, whatever the order of the imports.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

ENV_ID = "offshore_crane/ShipCrane-v0"


def register(gymnasium: ModuleType) -> None:
    """Registers the environment (once) with this ``gymnasium`` module."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="offshore_crane.envs.ship_crane:ShipCraneEnv",
            vector_entry_point="offshore_crane.envs.vector:ShipCraneVectorEnv",
        )


class _RegisteringLoader(importlib.abc.Loader):
    """Gymnasium's own loader, with the registration after it has executed the module."""

    def __init__(self, loader: importlib.abc.Loader) -> None:
        self._loader = loader

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self._loader.exec_module(module)
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _GymnasiumFinder)]
        try:
            register(module)
        except Exception as e:  # a Gymnasium this package does not support must still import
            warnings.warn(
                f"offshore_crane could not register {ENV_ID} with this Gymnasium: {e!r}", stacklevel=2
            )

    def __getattr__(self, name: str) -> Any:  # resources, source and the rest: the real loader's
        loader = self.__dict__.get("_loader")
        if loader is None:  # during copy or unpickling, before __init__
            raise AttributeError(name)
        return getattr(loader, name)


class _GymnasiumFinder(importlib.abc.MetaPathFinder):
    """Finds ``gymnasium`` as the rest of ``sys.meta_path`` would and wraps its loader. It stays
    until Gymnasium is imported: ``importlib.util.find_spec("gymnasium")``, the usual probe for
    an optional dependency, asks it too, and that spec is thrown away."""

    def __init__(self) -> None:
        self._finding = False

    def find_spec(
        self, name: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if name != "gymnasium" or self._finding:
            return None
        self._finding = True
        try:
            for finder in list(sys.meta_path):
                find = getattr(finder, "find_spec", None)
                spec: importlib.machinery.ModuleSpec | None = (
                    find(name, path, target) if finder is not self and find is not None else None
                )
                if spec is not None:
                    if spec.loader is not None:
                        spec.loader = _RegisteringLoader(spec.loader)
                    return spec
            return None
        finally:
            self._finding = False


def install() -> None:
    """Registers now if Gymnasium is imported, else when it is (a no-op if it is not installed
    and never imported)."""
    gymnasium = sys.modules.get("gymnasium")
    if gymnasium is not None:
        register(gymnasium)
    elif not any(isinstance(f, _GymnasiumFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _GymnasiumFinder())
