"""Registers the light room's environments with Gymnasium when Gymnasium is
imported, so `gym.make("lightroom/LightRoom-v0")` works with no import of
brickrl_sim first. Gymnasium 1.x reads no plugin entry points, so the wheel's
brickrl_sim-gym.pth imports this module at every Python start-up: it imports
nothing that start-up has not already loaded (not importlib.abc, not
warnings, not Gymnasium, not numpy) until Gymnasium itself is imported
(bench/startup_bench.py measures what it costs)."""

import sys


class _Loader:
    def __init__(self, inner):  # type: ignore[no-untyped-def]
        self.inner = inner

    def __getattr__(self, name):  # type: ignore[no-untyped-def]  # get_resource_reader, is_package, ...
        return getattr(self.inner, name)

    def create_module(self, spec):  # type: ignore[no-untyped-def]
        return self.inner.create_module(spec)

    def exec_module(self, module):  # type: ignore[no-untyped-def]
        # Gone once Gymnasium is really imported (not at a mere find_spec,
        # which "is it installed?" checks make without importing).
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _Finder)]
        self.inner.exec_module(module)
        try:
            from brickrl_sim.lightroom.envs import register_envs

            register_envs()
        except Exception as e:  # a broken light room must not break Gymnasium
            import warnings

            warnings.warn(f"brickrl_sim: light room not registered with Gymnasium: {e}", stacklevel=1)


class _Finder:
    def find_spec(self, name, path, target=None):  # type: ignore[no-untyped-def]
        if name != "gymnasium":
            return None
        from importlib.machinery import PathFinder  # loaded at start-up already

        spec = PathFinder.find_spec(name, path)
        if spec is not None and spec.loader is not None:
            spec.loader = _Loader(spec.loader)
        return spec


if "gymnasium" in sys.modules:
    from brickrl_sim.lightroom.envs import register_envs

    register_envs()
elif not any(isinstance(f, _Finder) for f in sys.meta_path):
    sys.meta_path.insert(0, _Finder())
