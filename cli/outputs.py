"""Image and manifest files, each written atomically (temporary file in place, then rename)."""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numpy as np


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix); rename it over ``path`` on success."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def tonemap(linear: np.ndarray, exposure: float, curve: str) -> np.ndarray:
    """Exposure (EV) then a tone curve (ACES fit of Narkowicz 2015, or a plain clamp), still linear."""
    x = np.asarray(linear, np.float32) * np.float32(2.0**exposure)
    if curve == "aces":
        x = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    return np.clip(x, 0.0, 1.0).astype(np.float32)


def to_srgb8(linear: np.ndarray, exposure: float = 0.0, curve: str = "aces") -> np.ndarray:
    """8-bit sRGB pixels of a linear image."""
    x = tonemap(linear, exposure, curve)
    s = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(np.clip(s, 0, 1) * 255).astype(np.uint8)


def write_exr(path: Path, linear: np.ndarray) -> None:
    """Linear float32 RGB OpenEXR."""
    import mitsuba as mi

    with atomic_path(path) as tmp:
        mi.Bitmap(np.ascontiguousarray(linear, np.float32)).write(str(tmp))


def write_png(path: Path, pixels: np.ndarray) -> None:
    """8-bit RGB PNG of sRGB pixels."""
    from PIL import Image

    with atomic_path(path) as tmp:
        Image.fromarray(pixels).save(tmp, format="PNG")


def read_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def write_json(path: Path, data: Any) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")


def file_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def contact_sheet(images: list[np.ndarray], columns: int | None = None, thumb: int = 256, gap: int = 4) -> np.ndarray:
    """The stages side by side in a grid, each scaled to fit ``thumb`` pixels, on dark gray."""
    from PIL import Image

    columns = columns or min(len(images), 6)
    thumbs = []
    for pixels in images:
        image = Image.fromarray(pixels)
        image.thumbnail((thumb, thumb), Image.Resampling.LANCZOS)
        thumbs.append(np.asarray(image))
    h = max(t.shape[0] for t in thumbs)
    w = max(t.shape[1] for t in thumbs)
    rows = -(-len(thumbs) // columns)
    sheet = np.full((rows * (h + gap) + gap, columns * (w + gap) + gap, 3), 32, np.uint8)
    for i, t in enumerate(thumbs):
        r, c = divmod(i, columns)
        y, x = gap + r * (h + gap), gap + c * (w + gap)
        sheet[y : y + t.shape[0], x : x + t.shape[1]] = t
    return sheet


def write_gif(path: Path, frames: list[np.ndarray], fps: float) -> None:
    """An animated GIF preview of a sequence (frames scaled to at most 480 px)."""
    from PIL import Image

    images = []
    for pixels in frames:
        image = Image.fromarray(pixels)
        image.thumbnail((480, 480), Image.Resampling.LANCZOS)
        images.append(image.convert("P", palette=Image.Palette.ADAPTIVE, colors=255))
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=max(int(1000 / fps), 20), loop=0)
