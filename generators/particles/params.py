"""Parameter models of the particle system (Reeves 1983), with the lecture's defaults.

Every stochastic attribute is Reeves' ``mean + Rand()·var`` with Rand uniform in
[-1, 1], plus an optional rate of change per second of the particle's life.
Coordinates are Y-up (gravity along -Y), as in the lecture's example code.
"""
from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from ..registry import Params

Vec3 = tuple[float, float, float]
Keyframes = list[tuple[float, float]]
ColorKeyframes = list[tuple[float, tuple[float, float, float]]]


class Range(Params):
    """A scalar attribute: initial value mean + Rand()·var, changing by ``rate`` per second of age."""

    mean: float = 0.0
    var: float = Field(0.0, ge=0, description="half-width of the uniform spread around the mean")
    rate: float = Field(0.0, description="change per second of the particle's age (Reeves' rate of change)")


class ColorRange(Params):
    """An RGB attribute: mean + Rand()·var per channel (one Rand per particle), plus a rate per second."""

    mean: Vec3 = (1.0, 1.0, 1.0)
    var: Vec3 = (0.0, 0.0, 0.0)
    rate: Vec3 = (0.0, 0.0, 0.0)


def _check_keyframes(frames: list, key: str) -> list:
    ts = [t for t, _ in frames]
    if frames and (min(ts) < 0 or max(ts) > 1 or ts != sorted(ts)):
        raise ValueError(f"{key}: keyframe times are fractions of the lifetime, increasing within [0, 1]")
    return frames


class Burst(Params):
    """A burst of ``count`` particles at time ``time`` (seconds of the animation), optionally elsewhere."""

    time: float
    count: int = Field(ge=0)
    position: Vec3 | None = Field(None, description="emitter centre for this burst (default: the emitter's)")
    color: Vec3 | None = Field(None, description="mean colour of this burst (default: color.mean)")


class Camera(Params):
    """The camera the screen-area emission rate is measured in (the CLI can fill it from the scene)."""

    position: Vec3 = (0.0, 1.0, 6.0)
    look_at: Vec3 = (0.0, 1.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov: float = Field(40.0, gt=0, lt=180, description="horizontal field of view in degrees")
    resolution: tuple[int, int] = (512, 512)


class Emission(Params):
    """How many particles are born per frame: N = mean + Rand()·var (Reeves' MeanParts, VarParts).

    With ``per_screen_area`` the mean and var are MeanParts_SA and VarParts_SA, per
    pixel of the emitter's projection in ``camera``.
    """

    mean: float = Field(50.0, ge=0, description="particles per frame (or per pixel with per_screen_area)")
    var: float = Field(10.0, ge=0, description="spread of the count per frame; var > mean clamps negative counts to 0")
    ramp: float = Field(0.0, description="change of the mean per second of simulation (Reeves' DeltaMeanParts)")
    per_screen_area: bool = False
    camera: Camera = Camera()
    start: float = Field(float("-inf"), description="no emission before this time (s)")
    stop: float = Field(float("inf"), description="no emission after this time (s)")
    initial: int = Field(0, ge=0, description="particles created at time 0 (the lecture's INITIAL_NUM_PARTICLES)")
    bursts: list[Burst] = []


class Velocity(Params):
    """Initial velocity: speed mean + Rand()·var, inside an ejection cone around a direction."""

    direction: Literal["normal", "radial", "fixed"] = Field(
        "normal", description="normal: the emitter surface normal; radial: away from the centre; fixed: along axis")
    axis: Vec3 = (0.0, 1.0, 0.0)
    cone: float = Field(0.0, ge=0, le=180, description="half-angle of the ejection cone, degrees")
    speed: Range = Range(mean=1.0)
    jitter: Vec3 = Field((0.0, 0.0, 0.0), description="extra per-axis velocity mean 0 + Rand()·jitter")


class Emitter(Params):
    """Where particles are born: a point, sphere, disc, rectangle, line, box volume, or the surface of a mesh."""

    shape: Literal["point", "sphere", "disc", "rectangle", "line", "box", "mesh"] = "point"
    center: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = Field((0.0, 1.0, 0.0), description="facing of a disc or rectangle")
    radius: float = Field(0.1, ge=0, description="sphere and disc radius")
    volume: bool = Field(False, description="sphere/disc: fill the inside instead of the boundary")
    size: tuple[float, float] = Field((1.0, 1.0), description="rectangle side lengths")
    tangent: Vec3 = Field((1.0, 0.0, 0.0), description="direction of the rectangle's first side")
    end: Vec3 = Field((1.0, 0.0, 0.0), description="line: runs from center to end")
    half_extent: Vec3 = Field((1.0, 1.0, 1.0), description="box: half its side lengths (the lecture's [-1, 1]³)")
    object: str | None = Field(None, description="mesh: name of another object of the scene to emit from")
    file: str | None = Field(None, description="mesh: a mesh file (PLY, OBJ, STL, GLB), relative to the config")
    within: tuple[Vec3, Vec3] | None = Field(None, description="mesh: only emit from faces whose centroid is inside this box")


class Turbulence(Params):
    """Curl-noise turbulence: a divergence-free acceleration field that swirls without compressing."""

    strength: float = Field(0.0, ge=0, description="acceleration amplitude, m/s²")
    scale: float = Field(1.0, gt=0, description="size of the swirls, m")
    speed: float = Field(0.5, ge=0, description="how fast the field evolves, 1/s")
    modes: int = Field(8, ge=1, le=64, description="random Fourier modes of the potential")


class Attractor(Params):
    """Attraction to a point with softened inverse-square falloff (negative strength repels)."""

    position: Vec3
    strength: float = 1.0
    softening: float = Field(0.1, gt=0)


class Springs(Params):
    """Springs between neighbouring particles (within ``radius``), Hooke's law with damping."""

    stiffness: float = Field(10.0, ge=0, description="1/s² per unit mass")
    rest_length: float = Field(0.1, ge=0)
    radius: float = Field(0.15, gt=0, description="particles closer than this are connected")
    damping: float = Field(0.5, ge=0, description="damping of the relative velocity along the spring, 1/s")


class Flocking(Params):
    """Boids: cohesion to the centre of mass (the lecture), separation and alignment (Reynolds 1987)."""

    cohesion: float = Field(1.0, ge=0, description="pull toward the centre of mass, 1/s²")
    cohesion_scope: Literal["global", "neighbours"] = Field(
        "global", description="global: the flock's centre of mass as in the lecture; neighbours: Reynolds' local one")
    separation: float = Field(2.0, ge=0, description="push away from neighbours closer than separation_radius")
    separation_radius: float = Field(0.2, gt=0)
    alignment: float = Field(1.0, ge=0, description="steer toward the neighbours' mean velocity, 1/s")
    radius: float = Field(0.5, gt=0, description="neighbourhood radius")
    max_speed: float | None = Field(3.0, gt=0)
    min_speed: float = Field(0.0, ge=0)


class Collider(Params):
    """What every collider shares: restitution e (normal speed scaled by e) and Coulomb friction."""

    restitution: float = Field(0.5, ge=0, le=1)
    friction: float = Field(0.0, ge=0)


class Plane(Collider):
    """The half-space below a plane is solid."""

    point: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 1.0, 0.0)


class SphereCollider(Collider):
    """A solid ball, or with ``inside`` a spherical container."""

    center: Vec3 = (0.0, 0.0, 0.0)
    radius: float = Field(1.0, gt=0)
    inside: bool = False


class BoxCollider(Collider):
    """An axis-aligned box: a container with ``inside`` (the lecture's [-1, 1]³ box), else a solid block."""

    min: Vec3 = (-1.0, -1.0, -1.0)
    max: Vec3 = (1.0, 1.0, 1.0)
    inside: bool = True

    @model_validator(mode="after")
    def _ordered(self) -> "BoxCollider":
        if any(lo >= hi for lo, hi in zip(self.min, self.max)):
            raise ValueError("box min must be below max on every axis")
        return self


class Heightfield(Collider):
    """Terrain y = h(x, z): a grid of heights over ``extent``, or another object's grid mesh."""

    heights: list[list[float]] | None = Field(None, description="rows along z, columns along x")
    extent: tuple[float, float, float, float] = Field((-1.0, -1.0, 1.0, 1.0), description="xmin, zmin, xmax, zmax")
    object: str | None = Field(None, description="name of a terrain object whose vertices form an x-z grid")

    @model_validator(mode="after")
    def _one_source(self) -> "Heightfield":
        if (self.heights is None) == (self.object is None):
            raise ValueError("give either heights or object")
        if self.heights is not None:
            widths = {len(row) for row in self.heights}
            if len(widths) != 1 or len(self.heights) < 2 or min(widths) < 2:
                raise ValueError("heights must be a grid: at least 2 rows, all of the same length (at least 2)")
        return self


class Collisions(Params):
    """Colliders, applied in this order after each substep."""

    planes: list[Plane] = []
    spheres: list[SphereCollider] = []
    boxes: list[BoxCollider] = []
    heightfields: list[Heightfield] = []


class Extinction(Params):
    """When a particle dies besides its lifetime: too transparent or out of a region."""

    min_opacity: float = Field(0.0, ge=0, le=1, description="die when opacity falls below this")
    region: tuple[Vec3, Vec3] | None = Field(None, description="die when leaving this box (min, max)")


class ParticleParams(Params):
    """A particle system: emission, attributes, dynamics, collisions and extinction, one stage per frame."""

    fps: float = Field(24.0, gt=0)
    frames: int = Field(48, ge=1, description="number of frames (stages)")
    preroll: float = Field(0.0, ge=0, le=600, description="seconds simulated before frame 0 (a fire already burning)")
    substeps: int = Field(4, ge=1, le=256, description="integration steps per frame")
    subframe_birth: bool = Field(True, description="spread births over the frame interval (no layered sheets)")

    emitter: Emitter = Emitter()
    emission: Emission = Emission()
    velocity: Velocity = Velocity()

    lifetime: Range = Range(mean=2.0, var=0.5)
    size: Range = Range(mean=0.03, var=0.01)
    color: ColorRange = ColorRange()
    opacity: Range = Range(mean=1.0)
    glow: Range = Field(Range(), description="emission strength (fire); emission = colour · glow")
    mass: Range = Range(mean=1.0)
    size_over_life: Keyframes = Field([], description="(age fraction, factor) keyframes multiplying the size")
    opacity_over_life: Keyframes = []
    glow_over_life: Keyframes = []
    color_over_life: ColorKeyframes = Field([], description="(age fraction, RGB) keyframes replacing the colour")

    shape: Literal["sphere", "ellipsoid", "streak"] = Field(
        "sphere", description="sphere; ellipsoid stretched along velocity; streak: a curve over the frame's motion")
    stretch: float = Field(0.5, ge=0, description="ellipsoid semi-axis grows by |v|·stretch/fps")
    role: Literal["surface", "fire", "smoke", "water", "snow"] = "surface"
    smoke_after: float | None = Field(
        None, gt=0, le=1, description="fire: particles older than this fraction of their life become role 'smoke'")

    gravity: Vec3 = (0.0, -9.81, 0.0)
    wind: Vec3 = Field((0.0, 0.0, 0.0), description="air velocity that drag pulls particles toward, m/s")
    drag: float = Field(0.0, ge=0, description="linear drag/viscosity, 1/s (a = -drag·(v - wind))")
    turbulence: Turbulence = Turbulence()
    attractors: list[Attractor] = []
    springs: Springs | None = None
    flocking: Flocking | None = None
    collisions: Collisions = Collisions()
    extinction: Extinction = Extinction()

    @field_validator("size_over_life", "opacity_over_life", "glow_over_life", "color_over_life")
    @classmethod
    def _keyframes(cls, value: list, info) -> list:
        return _check_keyframes(value, info.field_name)

    @field_validator("lifetime")
    @classmethod
    def _lifetime_positive(cls, value: Range) -> Range:
        if value.mean <= 0:
            raise ValueError(f"lifetime.mean must be positive (seconds), got {value.mean}")
        return value
