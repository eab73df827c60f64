"""Material configs -> Mitsuba BSDF/emitter dicts, and the default material of each part role."""
from __future__ import annotations

from typing import Any

from . import config as C

ROLE_DEFAULTS: dict[str, Any] = {
    "stem": C.Diffuse(type="diffuse", color=(0.32, 0.20, 0.11)),
    "leaf": C.Diffuse(type="diffuse", color=(0.16, 0.42, 0.09), two_sided=True),
    "flower": C.Diffuse(type="diffuse", color=(0.92, 0.45, 0.62), two_sided=True),
    "water": C.Plastic(type="plastic", color=(0.02, 0.07, 0.09)),  # a calm surface: sky reflections by Fresnel over dark water
    "rock": C.Diffuse(type="diffuse", color=(0.42, 0.38, 0.34)),
    "snow": C.Diffuse(type="diffuse", color=(0.92, 0.94, 0.97)),
    "smoke": C.Diffuse(type="diffuse", color=(0.35, 0.35, 0.37)),
    "fire": C.Emissive(type="emissive", color=(1.0, 0.55, 0.2), strength=1.0),
    "cloth": C.Checker(type="checker"),
}
DEFAULT_SURFACE = C.Diffuse(type="diffuse", color=(0.7, 0.7, 0.7))
GROUND = C.Diffuse(type="diffuse", color=(0.45, 0.43, 0.40))
VERTEX_COLOR = {two: C.VertexColor(type="vertex_color", two_sided=two) for two in (False, True)}


def material_for(obj: C.SceneObject, role: str, single_role: bool, has_colors: bool) -> Any:
    """The material a part gets: ``materials[role]``, else ``material`` (for role "surface" or an
    object with one role), else the role's default, else vertex colors when present, else gray."""
    if role in obj.materials:
        return obj.materials[role]
    if obj.material is not None and (role == "surface" or single_role):
        return obj.material
    if has_colors and role not in ("water", "fire"):
        return VERTEX_COLOR[role in ("leaf", "flower")]
    return ROLE_DEFAULTS.get(role, DEFAULT_SURFACE)


def rgb(value: Any) -> dict:
    """A Mitsuba RGB value from a color triple or a gray level."""
    v = [float(value)] * 3 if isinstance(value, (int, float)) else [float(x) for x in value]
    return {"type": "rgb", "value": v}


def _alpha(roughness: float) -> float:
    return max(float(roughness) ** 2, 1e-3)


def bsdf_dict(material: Any, has_colors: bool) -> dict:
    """The Mitsuba BSDF of a material (emissive materials get a black diffuse BSDF)."""
    kind = material.type
    if kind == "diffuse":
        bsdf = {"type": "diffuse", "reflectance": rgb(material.color)}
    elif kind == "plastic":
        bsdf = {"type": "plastic", "diffuse_reflectance": rgb(material.color)}
        if material.roughness > 0:
            bsdf = {"type": "roughplastic", "diffuse_reflectance": rgb(material.color), "alpha": _alpha(material.roughness)}
    elif kind == "conductor":
        bsdf = {"type": "conductor", "material": material.metal}
        if material.roughness > 0:
            bsdf = {"type": "roughconductor", "material": material.metal, "alpha": _alpha(material.roughness)}
    elif kind == "dielectric":
        bsdf = {"type": "dielectric", "int_ior": material.ior, "specular_transmittance": rgb(material.tint)}
        if material.roughness > 0:
            bsdf = {"type": "roughdielectric", "int_ior": material.ior, "alpha": _alpha(material.roughness), "specular_transmittance": rgb(material.tint)}
        return bsdf
    elif kind == "emissive":
        return {"type": "diffuse", "reflectance": rgb((0.0, 0.0, 0.0))}
    elif kind == "vertex_color":
        texture = {"type": "mesh_attribute", "name": "vertex_color"} if has_colors else rgb((0.7, 0.7, 0.7))
        bsdf = {"type": "diffuse", "reflectance": texture}
        if material.roughness is not None:  # (rough)plastic cannot take a mesh attribute in Mitsuba 3.9
            bsdf = {"type": "principled", "base_color": texture, "roughness": float(material.roughness)}
    elif kind == "checker":
        import mitsuba as mi

        texture = {
            "type": "checkerboard",
            "color0": rgb(material.color),
            "color1": rgb(material.color2),
            "to_uv": mi.ScalarTransform3f().scale([material.scale, material.scale]),
        }
        bsdf = {"type": "diffuse", "reflectance": texture}
    else:  # pragma: no cover - the config schema admits no other type
        raise ValueError(kind)
    return {"type": "twosided", "bsdf": bsdf} if material.two_sided else bsdf


def emitter_dict(material: Any, has_emission: bool) -> dict | None:
    """An area emitter for emissive materials or per-vertex emission, else None."""
    if has_emission:
        scale = material.strength if material.type == "emissive" else 1.0
        return {"type": "area", "radiance": {"type": "mesh_attribute", "name": "vertex_emission", "scale": scale}}
    if material.type == "emissive":
        return {"type": "area", "radiance": rgb([c * material.strength for c in material.color])}
    return None
