"""brickrl: host side of the LEGO Mindstorms learning robot."""

from importlib.metadata import PackageNotFoundError, version

# pyproject.toml holds the one version; this reads it from the installed metadata.
try:
    __version__ = version("brickrl")
except PackageNotFoundError:  # a checkout on sys.path, never installed
    __version__ = "0+unknown"
