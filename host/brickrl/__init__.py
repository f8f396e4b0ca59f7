"""brickrl: host side of the LEGO Mindstorms learning robot."""

__version__ = "0.1.0"
