"""Parameter models of the terrain generators, with the lecture's and the literature's defaults."""
from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from ..registry import Params
from .erosion import Erosion
from .noise import octave_count
from .surface import Palette


def levels_of(grid: int) -> int:
    """n for a grid of 2^n + 1 samples."""
    return (grid - 1).bit_length() - 1


class ProfileParams(Params):
    """A 1-D mountain profile between two given points, drawn as a filled silhouette in the XY plane."""

    iterations: int = Field(6, ge=0, le=24, description="rounds of midpoint insertion; stage k has 2^k + 1 points")
    start: tuple[float, float] = Field((-5.0, 0.0), description="(x, y) of the given segment's left end")
    end: tuple[float, float] = Field((5.0, 0.0), description="(x, y) of the given segment's right end")
    base: float = Field(0.0, description="the silhouette is filled down to this y (or the profile's lowest point)")
    depth: float = Field(0.0, ge=0, description="0: a flat figure facing the camera; > 0: a wall this thick along Z")
    line_width: float = Field(0.03, ge=0, description="radius of the drawn ridge line (role 'ridge'); 0 draws none")

    @field_validator("end")
    @classmethod
    def _ordered(cls, end: tuple[float, float], info) -> tuple[float, float]:
        start = info.data.get("start")
        if start is not None and end[0] <= start[0]:
            raise ValueError(f"end x ({end[0]}) must be greater than start x ({start[0]})")
        return end


class Midpoint1DParams(ProfileParams):
    """Lecture: y_new = (y_i + y_{i+1})/2 + P(s)·(x_{i+1} − x_i)·Random(x_new), P(s) = roughness·decay^s."""

    roughness: float = Field(1.0, ge=0, description="scale of P(s); 0 gives the straight segment")
    decay: float = Field(0.5, gt=0, le=1, description="P(s) = roughness·decay^s; the lecture's 2^-s is 0.5")
    random: Literal["uniform", "symmetric", "gaussian"] = Field(
        "uniform", description="Random(x): uniform in [0, 1] (lecture, peaks only rise), in [-1, 1], or N(0, 1)")


class MidpointParams(ProfileParams):
    """Random midpoint displacement: y_mid = (y(a) + y(b))/2 + r, r = s·r_g·|b − a|, r_g ~ N(0, 1)."""

    roughness: float = Field(0.25, ge=0, description="s: the user-selected roughness factor")
    hurst: float = Field(1.0, gt=0, le=1, description="H: r = s·r_g·L·(|b − a|/L)^H; H = 1 is the lecture's rule")


class SurfaceParams(Params):
    """Colours and water shared by the terrain surfaces."""

    palette: Palette = Field(default_factory=Palette, description="colours by altitude and slope")
    sea_level: float | None = Field(None, ge=0, le=1, description="water plane at this fraction of the height range")


class TrianglesParams(SurfaceParams):
    """2-D fractal mountain: triangles split into four, edge midpoints displaced along y."""

    iterations: int = Field(6, ge=0, le=14, description="subdivision levels; one triangle gives 4^n faces")
    initial: Literal["triangle", "square", "hexagon"] = Field("hexagon", description="built-in initial mesh")
    mesh: str | None = Field(None, description="initial mesh file (PLY/OBJ/STL/GLB, relative to the config)")
    size: float = Field(10.0, gt=0, description="width of the built-in initial mesh in metres")
    roughness: float = Field(0.12, ge=0, description="s in r = s·r_g·|b − a|")
    hurst: float = Field(1.0, gt=0, le=1, description="H: r = s·r_g·L·(|b − a|/L)^H; H = 1 is the lecture's rule")


class HeightfieldParams(SurfaceParams):
    """A square heightfield on a (2^n + 1)^2 grid, stages = refinement levels, then erosion."""

    grid: int = Field(257, description="samples per side: 2^n + 1 (3, 5, 9, …, 257, 513, 1025, 2049, 4097)")
    size: float = Field(10.0, gt=0, description="width of the terrain in metres (X and Z)")
    height: float = Field(2.5, gt=0, description="height of the finest level's range in metres")
    hurst: float = Field(0.8, gt=0, le=1, description="H: roughness exponent; fractal dimension 3 − H")
    noise: Literal["uniform", "gaussian"] = Field(
        "uniform", description="offset distribution (unit variance; uniform is 4x faster to draw)")
    erosion: Erosion | None = Field(None, description="optional thermal or hydraulic erosion after the last level")
    skirt: float = Field(0.0, ge=0, description="walls from the border down to y = −skirt (a diorama block); 0: none")

    @field_validator("grid")
    @classmethod
    def _dyadic(cls, grid: int) -> int:
        if grid < 2 or (grid - 1) & (grid - 2):
            below = 1 << ((grid - 1).bit_length() - 1) if grid > 2 else 1
            raise ValueError(f"grid must be 2^n + 1 (…, 129, 257, 513, 1025, …); {grid} is not (try {below + 1} or {2 * below + 1})")
        return grid


class DiamondSquareParams(HeightfieldParams):
    """Diamond-square (Fournier, Fussell & Carpenter 1982; Miller 1986)."""

    periodic: bool = Field(False, description="wrap the diamond step around: a seamless, tileable terrain")


class FbmParams(HeightfieldParams):
    """Fractional Brownian motion, power ∝ |f|^-(2H+2): by spectral synthesis (Voss 1985; level k adds
    frequencies up to 2^(k-1)), or as octaves of gradient noise (Musgrave), or Musgrave's ridged multifractal."""

    method: Literal["spectral", "octaves", "ridged"] = Field(
        "spectral", description="spectral: FFT synthesis; octaves: sum of gradient-noise octaves; ridged: ridged multifractal")
    octaves: int | None = Field(None, ge=1, le=24, description="octaves/ridged: number of octaves; default: down to 2 samples per lattice cell")
    lacunarity: float = Field(2.0, gt=1, le=4, description="octaves/ridged: frequency ratio of successive octaves")
    frequency: float = Field(2.0, gt=0, description="octaves/ridged: noise lattice cells across the terrain in the first octave")
    offset: float = Field(1.0, gt=0, le=2, description="ridged: signal = (offset − |noise|)²; higher gives broader ridges")
    gain: float = Field(2.0, ge=0, description="ridged: weight of an octave = clamp(gain·previous signal, 0, 1)")

    def octave_total(self) -> int:
        """The number of noise octaves (octaves and ridged methods)."""
        return self.octaves or octave_count(self.grid, self.frequency, self.lacunarity)
