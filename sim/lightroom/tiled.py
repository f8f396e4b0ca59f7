"""Copies of one world side by side: `TiledWorld(room, n, copies, seed)`
holds copies x n robots, and copy k (robots k*n .. k*n+n-1) meets exactly
the starts, wheel slips and sensor noise that `World(room, n, seed)` would
give its n robots. Many policies can then be compared on the same starts in
one vectorised run, and each one's result is the one it gets alone."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .room import Room
from .world import World


class _TiledRng:
    """Draws for one copy, repeated for every copy (robots are copy-major)."""

    def __init__(self, seed: int, copies: int) -> None:
        self.rng, self.copies = np.random.default_rng(seed), copies

    def _one(self, size: int | tuple[int, ...]) -> tuple[int, ...]:
        shape = (size,) if isinstance(size, int) else tuple(size)
        if shape[-1] % self.copies:
            raise ValueError(f"a draw of {shape} does not split into {self.copies} copies")
        return (*shape[:-1], shape[-1] // self.copies)

    def uniform(self, low: float, high: float, size: int) -> npt.NDArray[np.float64]:
        return np.tile(self.rng.uniform(low, high, self._one(size)), self.copies)

    def standard_normal(self, size: tuple[int, ...]) -> npt.NDArray[np.float64]:
        one = self.rng.standard_normal(self._one(size))
        return np.tile(one, (1,) * (one.ndim - 1) + (self.copies,))


class TiledWorld(World):
    def __init__(self, room: Room, n: int, copies: int, seed: int = 1) -> None:
        self.copies = copies
        super().__init__(room, n * copies, seed)

    def _make_rng(self, seed: int) -> _TiledRng:  # type: ignore[override]
        return _TiledRng(seed, self.copies)
