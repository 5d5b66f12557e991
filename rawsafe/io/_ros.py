"""The ``ros`` extra's file readers: a map's YAML (PyYAML) and its image (Pillow, which matplotlib brings)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._extras import require
from ..errors import InvalidArgument


def read_yaml(path: Path) -> dict:
    require("ros")
    import yaml

    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidArgument(str(path), f"cannot be read ({exc.strerror})") from None
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise InvalidArgument(str(path), f"is not a YAML map file ({type(exc).__name__})") from None
    if not isinstance(doc, dict):
        raise InvalidArgument(str(path), f"must hold a mapping of map parameters, got {type(doc).__name__}")
    return doc


def read_map_image(path: Path, field: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The map image as map_server reads it: (shade, opacity), shade the mean of the colour channels on a
    scale 0.0 (black) to 1.0 (white), row 0 at the top, and opacity the alpha channel on 0.0 (transparent) to
    1.0 (opaque), None for an image without one.  8- and 16-bit images of any PGM maxval (Pillow scales a
    PGM's maxval to the full range), grey, RGB, palette and their alpha forms; anything else is refused
    naming its mode, never read with its values clipped."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            mode = im.mode
            if mode in ("1", "P", "PA"):
                im = im.convert("RGBA" if mode != "1" and ("transparency" in im.info or mode == "PA") else "L")
                mode = im.mode
            if mode in ("I", "I;16", "I;16B", "I;16L", "I;16N"):
                values = np.asarray(im, dtype=np.int64)
                if values.min() < 0 or values.max() > 65535:
                    raise InvalidArgument(field, f"{path}: a {mode} image with values outside 0..65535 (not a "
                                                 "16-bit map)")
                return values / 65535.0, None
            if mode not in ("L", "LA", "RGB", "RGBA"):
                raise InvalidArgument(field, f"{path}: image mode {mode!r} is not a map image (grey, RGB, with "
                                             "or without alpha, 8 or 16 bits)")
            values = np.asarray(im, dtype=np.float64) / 255.0
    except FileNotFoundError:
        raise InvalidArgument(field, f"{path} does not exist") from None
    except (OSError, UnidentifiedImageError) as exc:
        raise InvalidArgument(field, f"{path} is not an image ({exc})") from None
    if mode == "L":
        return values, None
    colour = values[..., :1] if mode == "LA" else values[..., :3]
    alpha = values[..., -1] if mode in ("LA", "RGBA") else None
    return colour.mean(axis=-1), alpha
