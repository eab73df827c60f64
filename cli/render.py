"""Variant choice and rendering: the scene is built once and updated in place per stage."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from natsim.generators import jit

from . import config as C
from .assemble import build_scene, update_scene
from .framing import View
from .shapes import ShapeData
from .yamlsource import ConfigError

FAST_PATH_HINT = "install libLLVM 19 (Debian/Ubuntu: `apt-get install libllvm19`) or point DRJIT_LIBLLVM_PATH at a libLLVM >= 16"


def _cuda_usable() -> bool:
    try:
        import drjit as dr

        return bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # noqa: BLE001 - any failure to initialise CUDA means "not here"
        return False


def choose_variant(requested: str, where: str = "render.variant") -> tuple[str, str | None]:
    """(variant, warning): the fastest usable variant for ``auto``, else the one asked for.

    The LLVM check runs before drjit ever loads libLLVM (a bad one aborts the process).
    A requested variant that cannot run here is a ConfigError.
    """
    ok, reason = jit.llvm_status()  # pins DRJIT_LIBLLVM_PATH before mitsuba is imported
    import mitsuba as mi

    available = set(mi.variants())
    if requested == "auto":
        if "cuda_ad_rgb" in available and _cuda_usable():
            return "cuda_ad_rgb", None
        if "llvm_ad_rgb" in available and ok:
            return "llvm_ad_rgb", None
        return "scalar_rgb", f"warning: using the slow scalar_rgb variant because the LLVM backend is unusable ({reason}); for the 2-4x faster llvm_ad_rgb, {FAST_PATH_HINT}."
    if requested not in available:
        raise ConfigError(f"{where}: Mitsuba here has no variant {requested!r} (it has {', '.join(sorted(available))}).")
    if requested.startswith("llvm") and not ok:
        raise ConfigError(f"{where}: {requested} cannot run here: {reason}; {FAST_PATH_HINT}, or use variant auto.")
    if requested.startswith("cuda") and not _cuda_usable():
        raise ConfigError(f"{where}: {requested} needs an NVIDIA GPU with CUDA, and none is usable here; use variant auto.")
    return requested, None


def activate(variant: str) -> None:
    import mitsuba as mi

    if mi.variant() != variant:
        mi.set_variant(variant)


@dataclass
class Renderer:
    """Renders stages of one scene: the first builds it, later ones swap buffers in place.

    A stage whose set of shapes or materials differs from the built scene rebuilds it
    (counted in ``rebuilds``), and so does any change of buffer size in scalar variants.
    """

    view: View
    settings: C.RenderSettings
    lights: list
    base_dir: Path
    scene: Any = None
    params: Any = None
    signature: dict = field(default_factory=dict)
    rebuilds: int = 0

    def render(self, shapes: dict[str, ShapeData], seed: int, spp: int) -> tuple[np.ndarray, dict[str, float]]:
        """Linear RGB float32 (H,W,3) of the given shapes, and the seconds spent on setup and render."""
        import mitsuba as mi

        start = time.perf_counter()
        signature = {key: shape.signature for key, shape in shapes.items()}
        if mi.variant().startswith("scalar"):
            # Scalar SceneParameters cannot take buffers of another size; it compiles no
            # kernels either, so a rebuild costs no more than the update would.
            signature = {key: sig + (len(shapes[key].positions), len(shapes[key].indices)) for key, sig in signature.items()}
        if self.scene is None or signature != self.signature:
            self.scene = build_scene(shapes, self.view, self.settings, self.lights, self.base_dir)
            self.params = mi.traverse(self.scene)
            self.signature = signature
            self.rebuilds += 1
        else:
            update_scene(self.params, shapes)
        built = time.perf_counter()
        image = mi.render(self.scene, spp=spp, seed=seed)
        pixels = np.array(image, dtype=np.float32)
        done = time.perf_counter()
        return pixels, {"scene": built - start, "render": done - built}
