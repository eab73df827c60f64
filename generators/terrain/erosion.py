"""Erosion post-passes on a heightfield in world units, closed at the border (mass is conserved).

Thermal erosion after Musgrave, Kolb & Mace (1989): material above the talus angle
slides to lower neighbours. Hydraulic erosion is the virtual-pipe shallow-water model of
Mei, Decaudin & Hu (2007) with sediment carried conservatively with the water flux
(instead of their semi-Lagrangian advection, which does not conserve mass). Droplet erosion
(Beyer 2015, see droplets.py) carves the gullies and valleys the grid model only hints at.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..errors import SimulationError
from ..registry import Params
from .droplets import erode_droplets

# (row offset, col offset) of the four neighbours: north, south, west, east
_SHIFTS = ((-1, 0), (1, 0), (0, -1), (0, 1))


MAX_STEPS = 1_000_000  # thermal/hydraulic time steps over all erosion stages
MAX_DROPLETS = 50_000_000  # droplets over all erosion stages


class Erosion(Params):
    """Erosion after the refinement stages: each iteration is one extra stage of ``steps`` time steps."""

    type: Literal["thermal", "hydraulic", "droplets"] = Field(
        "thermal", description="talus-angle slumping, grid rain and rivers (pipe model), or rain droplets (Beyer 2015)")
    iterations: int = Field(4, ge=0, le=1000, description="erosion stages after the last refinement stage")
    steps: int = Field(50, ge=1, le=100_000, description="thermal, hydraulic: time steps per erosion stage")
    talus: float = Field(30.0, gt=0, lt=90, description="thermal: angle of repose in degrees")
    rate: float = Field(0.5, gt=0, le=0.5, description="thermal: fraction of the excess moved per step (Musgrave's c)")
    rain: float = Field(0.002, ge=0, description="hydraulic: water added per step, metres")
    capacity: float = Field(0.05, gt=0, description="hydraulic: sediment carried per metre of water flux and unit slope (K_c)")
    dissolve: float = Field(0.02, gt=0, le=1, description="hydraulic: fraction of the capacity deficit eroded per step (K_s)")
    deposit: float = Field(0.1, gt=0, le=1, description="hydraulic: fraction of the capacity excess deposited per step (K_d)")
    evaporation: float = Field(0.02, ge=0, lt=1, description="hydraulic, droplets: fraction of the water evaporated per step")
    droplets: int = Field(20000, ge=1, le=10_000_000, description="droplets: rain drops per erosion stage")
    lifetime: int = Field(40, ge=1, le=10_000, description="droplets: most steps (one cell each) a drop runs")
    inertia: float = Field(0.05, ge=0, lt=1, description="droplets: how much a drop keeps its direction (0: follows the gradient)")
    carry: float = Field(4.0, gt=0, description="droplets: sediment capacity factor K in max(−Δh, min_slope)·speed·water·K")
    min_slope: float = Field(0.01, ge=0, description="droplets: least slope in the capacity (drops on flats still carry)")
    erode_speed: float = Field(0.3, gt=0, le=1, description="droplets: fraction of the free capacity taken from the ground per step")
    deposit_speed: float = Field(0.3, gt=0, le=1, description="droplets: fraction of the excess sediment dropped per step")
    gravity: float = Field(4.0, gt=0, description="droplets: speed² gained per unit of height lost")
    radius: float = Field(3.0, ge=1, le=8, description="droplets: radius in cells of the erosion brush")

    @model_validator(mode="after")
    def _bounded_work(self) -> "Erosion":
        work, limit, what = (self.iterations * self.droplets, MAX_DROPLETS, "droplets") if self.type == "droplets" else (self.iterations * self.steps, MAX_STEPS, "steps")
        if work > limit:
            raise ValueError(f"iterations x {what} = {work:,} is more than {limit:,}; erosion would run for hours. Lower iterations or {what}")
        return self


def _pair(shape: tuple[int, int], dr: int, dc: int) -> tuple[tuple[slice, slice], tuple[slice, slice]]:
    """Slices (source, neighbour) of all cells that have a neighbour at (dr, dc)."""
    rows, cols = shape

    def axis(d: int, n: int) -> tuple[slice, slice]:
        if d < 0:
            return slice(1, n), slice(0, n - 1)
        if d > 0:
            return slice(0, n - 1), slice(1, n)
        return slice(0, n), slice(0, n)

    (rs, rn), (cs, cn) = axis(dr, rows), axis(dc, cols)
    return (rs, cs), (rn, cn)


def _transfer(h: np.ndarray, flows: list[np.ndarray]) -> None:
    """Move amount flows[d][src] from each cell to its neighbour d (exactly conservative)."""
    for (dr, dc), flow in zip(_SHIFTS, flows):
        src, dst = _pair(h.shape, dr, dc)
        h[src] -= flow[src]
        h[dst] += flow[src]


def thermal_step(h: np.ndarray, cell: float, talus_deg: float, rate: float) -> None:
    """One thermal step in place: a cell whose drop d_i to a neighbour exceeds T = tan(talus)·cell
    moves rate·(d_max − T) downhill, shared in proportion to each neighbour's excess d_i − T."""
    threshold = np.tan(np.radians(talus_deg)) * cell
    excess = []
    for dr, dc in _SHIFTS:
        src, dst = _pair(h.shape, dr, dc)
        e = np.zeros_like(h)
        e[src] = np.maximum(h[src] - h[dst] - threshold, 0.0)
        excess.append(e)
    total = excess[0] + excess[1] + excess[2] + excess[3]
    biggest = np.maximum(np.maximum(excess[0], excess[1]), np.maximum(excess[2], excess[3]))
    moved = rate * 0.5 * biggest / np.where(total > 0, total, 1.0)
    _transfer(h, [e * moved for e in excess])


class HydraulicState:
    """Water depth, suspended sediment and outflow fluxes of the pipe model, on the terrain's grid."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self.water = np.zeros(shape)
        self.sediment = np.zeros(shape)
        self.flux = [np.zeros(shape) for _ in _SHIFTS]


def hydraulic_step(h: np.ndarray, state: HydraulicState, cell: float, p: Erosion, conductance: float = 0.2) -> None:
    """One pipe-model step in place (fluxes in metres of water per step; g·dt·A/l folded into
    ``conductance``): rain, outflow driven by the water-surface drop, water and sediment moved
    with the flux, erosion/deposition towards the capacity K_c·|q|·sin(tilt), evaporation."""
    w, s = state.water, state.sediment
    w += p.rain
    surface = h + w
    outflow = np.zeros_like(h)
    for (dr, dc), f in zip(_SHIFTS, state.flux):
        src, dst = _pair(h.shape, dr, dc)
        f[src] = np.maximum(0.0, f[src] + conductance * (surface[src] - surface[dst]))
        outflow += f
    scale = np.minimum(1.0, w / np.maximum(outflow, 1e-30))
    carried = s / np.maximum(w, 1e-30)
    for f in state.flux:
        f *= scale
    _transfer(s, [f * carried for f in state.flux])
    _transfer(w, state.flux)
    np.maximum(w, 0.0, out=w)
    q = np.abs(state.flux[3] - state.flux[2]) + np.abs(state.flux[1] - state.flux[0])
    dz, dx = np.gradient(h, cell)
    tilt = np.sqrt(dx * dx + dz * dz)
    sine = np.maximum(tilt / np.sqrt(1.0 + tilt * tilt), 0.05)
    capacity = p.capacity * q * sine
    change = np.where(capacity > s, p.dissolve * (capacity - s), -p.deposit * (s - capacity))
    np.maximum(change, -s, out=change)  # cannot deposit more than is suspended
    h -= change
    s += change
    w *= 1.0 - p.evaporation


def erode(heights: np.ndarray, cell: float, p: Erosion, rng: np.random.Generator):
    """Yield the eroded heightfield (float64, world units) after each of ``p.iterations`` stages,
    together with the mass still suspended as sediment (droplets start from ``rng``)."""
    h = np.array(heights, dtype=np.float64)
    state = HydraulicState(h.shape) if p.type == "hydraulic" else None
    batch = max(256, h.size // 32)  # drops running at once: sparse enough that few share a cell
    for _ in range(p.iterations):
        if p.type == "droplets":
            h /= cell  # droplets work in cell units: slopes and speeds do not depend on the grid spacing
            erode_droplets(h, rng, p.droplets, p, batch)
            h *= cell
        elif state is None:
            for _ in range(p.steps):
                thermal_step(h, cell, p.talus, p.rate)
        else:
            for _ in range(p.steps):
                hydraulic_step(h, state, cell, p)
        if not np.isfinite(h).all():
            raise SimulationError(f"{p.type} erosion became unstable (NaN/Inf); lower erosion.rate or erosion.rain")
        yield h, (0.0 if state is None else float(state.sediment.sum()))
