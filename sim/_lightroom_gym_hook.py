"""Registers the light room's environments with Gymnasium when Gymnasium is
imported, so `gym.make("lightroom/LightRoom-v0")` works with no import of
lightroom first. Gymnasium 1.x reads no plugin entry points, so the wheel's
lightroom-gym.pth imports this module at start-up; it imports nothing
itself (not Gymnasium, not numpy) until Gymnasium is imported."""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType


class _Loader(importlib.abc.Loader):
    def __init__(self, inner: importlib.abc.Loader) -> None:
        self.inner = inner

    def __getattr__(self, name: str) -> object:  # get_resource_reader, get_source, is_package, ...
        return getattr(self.inner, name)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.inner.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        # Gone once Gymnasium is really imported (not at a mere find_spec,
        # which "is it installed?" checks make without importing).
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _Finder)]
        self.inner.exec_module(module)
        try:
            from lightroom.envs import register_envs

            register_envs()
        except Exception as e:  # a broken lightroom must not break Gymnasium
            warnings.warn(f"lightroom: not registered with Gymnasium: {e}", stacklevel=1)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):  # type: ignore[no-untyped-def]
        if name != "gymnasium":
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is not None and spec.loader is not None:
            spec.loader = _Loader(spec.loader)
        return spec


if "gymnasium" in sys.modules:
    from lightroom.envs import register_envs

    register_envs()
elif not any(isinstance(f, _Finder) for f in sys.meta_path):
    sys.meta_path.insert(0, _Finder())
