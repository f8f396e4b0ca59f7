"""A simulated pouring task: a tilted container, liquid over its lip, a scale under it."""

from .container import Container
from .task import PourConfig, PouringTask, PourResult, Scale, pour

__all__ = ["Container", "PourConfig", "PourResult", "PouringTask", "Scale", "pour"]
