"""The container: a rectangular box tilted about its pouring lip, liquid leaving over the lip.

Geometry (container frame, the lip at x = 0): inner width W (in the tilt plane), depth D (the
lip's width), height H. Tilted by theta toward the lip, the liquid's surface is horizontal in the
world, so in the container it is the line s(x) = a - x tan(theta). The most the box holds with
the surface through the lip, per unit depth:

    C(theta) / D = W H - W^2 tan(theta) / 2        when W tan(theta) <= H
                 = H^2 / (2 tan(theta))            otherwise (the surface meets the bottom)

Liquid beyond C(theta), E = V - C(theta), stands as a layer of head h = E / S over the lip, S the
free surface's area at the lip's level, S = D * min(W, H / tan(theta)) / cos(theta). It leaves
over the lip as over a sharp-crested rectangular weir (Torricelli's v = sqrt(2 g h) integrated
over the head):

    Q = Cd * (2/3) * D * sqrt(2 g) * h^(3/2)

so dE/dt = -k E^(3/2) with k = Cd (2/3) D sqrt(2 g) / S^(3/2). At a fixed angle this has the exact
solution E(t + dt) = E / (1 + k dt sqrt(E) / 2)^2, used for each step: no step size makes it
overshoot or go negative. The angle is clipped to [0, theta_max] (theta_max below 90 degrees:
the box never turns over).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
G = 9.81


@dataclass(frozen=True)
class Container:
    width: float = 0.08  # m, in the tilt plane
    depth: float = 0.08  # m, the lip's width
    height: float = 0.12  # m
    cd: float = 0.62  # weir discharge coefficient (sharp crest)
    theta_max: float = 1.5  # rad, 86 degrees

    @property
    def volume(self) -> float:
        return self.width * self.depth * self.height

    def capacity(self, theta: FloatArray) -> FloatArray:
        """Volume (m^3) the box holds tilted by theta with the surface at the lip."""
        t = np.tan(np.clip(theta, 0.0, self.theta_max))
        w, h = self.width, self.height
        trapezoid = w * h - w * w * t / 2.0
        triangle = h * h / (2.0 * np.maximum(t, 1e-12))
        return self.depth * np.where(w * t <= h, trapezoid, triangle)

    def surface(self, theta: FloatArray) -> FloatArray:
        """Free surface area (m^2) at the lip's level."""
        th = np.clip(theta, 0.0, self.theta_max)
        t = np.tan(th)
        run = np.minimum(self.width, self.height / np.maximum(t, 1e-12))
        return self.depth * run / np.cos(th)

    def weir_k(self, theta: FloatArray) -> FloatArray:
        return self.cd * (2.0 / 3.0) * self.depth * np.sqrt(2.0 * G) / self.surface(theta) ** 1.5

    def step(self, volume: FloatArray, theta: FloatArray, dt: float) -> FloatArray:
        """Volume left after dt at angle theta (the exact weir solution over the step)."""
        cap = self.capacity(theta)
        excess = np.maximum(volume - cap, 0.0)
        left = excess / (1.0 + self.weir_k(theta) * dt * np.sqrt(excess) / 2.0) ** 2
        return np.where(excess > 0.0, cap + left, volume)

    def pour_start(self, volume: float) -> float:
        """The angle (rad) at which liquid first reaches the lip."""
        a = volume / self.depth
        w, h = self.width, self.height
        if a >= w * h / 2.0:  # the surface reaches the lip before it meets the bottom
            return float(np.arctan(2.0 * (w * h - a) / (w * w)))
        return float(np.arctan(h * h / (2.0 * a)))
