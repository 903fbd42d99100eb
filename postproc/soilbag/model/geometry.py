"""Geometry of the 2D soilbag model: the stadium on which the bag particles'
centres lie (two semicircles of radius r0 = H/2 joined by straight sides of
length l0 = B - H; perimeter L0 = 2 pi r0 + 2 l0, paper Eq. 8; enclosed area
S0 = pi r0^2 + 2 r0 l0, Eq. 9), the paper's bag-particle spacing, and the
rectangle of a biaxial sample.  Every length in metres, per metre of thickness.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PAPER_SPACING_RATIO = 0.9142 / (180 * 0.005)  # L0 / (n d_bag) in the paper: 1.0158


@dataclass(frozen=True)
class Stadium:
    """Two semicircles of radius r0 joined by straight sides of length l0,
    centred at (xc, yc); the bag particles' centreline."""
    width: float          # B
    height: float         # H
    xc: float = 0.0
    yc: float = 0.0

    def __post_init__(self):
        if not (self.width >= self.height > 0):
            raise ValueError(f"stadium needs B >= H > 0, got B={self.width}, H={self.height}")

    @property
    def r0(self) -> float:
        return 0.5 * self.height

    @property
    def l0(self) -> float:
        return self.width - self.height

    @property
    def perimeter(self) -> float:   # Eq. 8
        return 2 * math.pi * self.r0 + 2 * self.l0

    @property
    def area(self) -> float:        # Eq. 9
        return math.pi * self.r0 ** 2 + 2 * self.r0 * self.l0

    def inset(self, d: float) -> "Stadium":
        """The stadium offset inward by d (same centre)."""
        return Stadium(self.width - 2 * d, self.height - 2 * d, self.xc, self.yc)

    def point(self, s: float) -> tuple[float, float]:
        """Point at arc length s (mod L0), counter-clockwise from the middle of the bottom side."""
        r, l = self.r0, self.l0
        s = s % self.perimeter
        half = 0.5 * l
        if s < half:                                   # bottom side, going right
            return self.xc + s, self.yc - r
        s -= half
        if s < math.pi * r:                            # right semicircle
            a = -0.5 * math.pi + s / r
            return self.xc + half + r * math.cos(a), self.yc + r * math.sin(a)
        s -= math.pi * r
        if s < l:                                      # top side, going left
            return self.xc + half - s, self.yc + r
        s -= l
        if s < math.pi * r:                            # left semicircle
            a = 0.5 * math.pi + s / r
            return self.xc - half + r * math.cos(a), self.yc + r * math.sin(a)
        s -= math.pi * r
        return self.xc - half + s, self.yc - r         # bottom side, back to the start

    def bounds(self, margin: float) -> tuple[float, float, float, float]:
        """xlo, xhi, ylo, yhi of the centres of disks of radius `margin` inside."""
        half = 0.5 * self.l0
        return (self.xc - half - self.r0 + margin, self.xc + half + self.r0 - margin,
                self.yc - self.r0 + margin, self.yc + self.r0 - margin)

    def contains(self, x: np.ndarray, y: np.ndarray, margin: np.ndarray | float = 0.0) -> np.ndarray:
        """True where a disk of radius `margin` at (x, y) lies inside."""
        half = 0.5 * self.l0
        dx = np.maximum(np.abs(np.asarray(x) - self.xc) - half, 0.0)
        dy = np.asarray(y) - self.yc
        return np.hypot(dx, dy) <= self.r0 - margin


def default_bag_count(stadium: Stadium, d_bag: float) -> int:
    return max(3, int(round(stadium.perimeter / (PAPER_SPACING_RATIO * d_bag))))


@dataclass(frozen=True)
class Rectangle:
    """The W x H rectangle centred at (xc, yc) that holds a biaxial sample
    (its edges are the walls' planes)."""
    width: float
    height: float
    xc: float = 0.0
    yc: float = 0.0

    def __post_init__(self):
        if not (self.width > 0 and self.height > 0):
            raise ValueError(f"rectangle needs W > 0, H > 0, got W={self.width}, H={self.height}")

    @property
    def area(self) -> float:
        return self.width * self.height

    @property
    def edges(self) -> tuple[float, float, float, float]:
        """x_left, x_right, y_bottom, y_top."""
        return (self.xc - 0.5 * self.width, self.xc + 0.5 * self.width,
                self.yc - 0.5 * self.height, self.yc + 0.5 * self.height)

    def bounds(self, margin: float) -> tuple[float, float, float, float]:
        xl, xr, yb, yt = self.edges
        return xl + margin, xr - margin, yb + margin, yt - margin

    def contains(self, x: np.ndarray, y: np.ndarray, margin: np.ndarray | float = 0.0) -> np.ndarray:
        xl, xr, yb, yt = self.bounds(0.0)
        x, y = np.asarray(x), np.asarray(y)
        return (x - margin >= xl) & (x + margin <= xr) & (y - margin >= yb) & (y + margin <= yt)
