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


def read_map_image(path: Path, field: str) -> np.ndarray:
    """The map image as 8-bit grey values, row 0 at the top."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("L"), dtype=np.uint8)
    except FileNotFoundError:
        raise InvalidArgument(field, f"{path} does not exist") from None
    except (OSError, UnidentifiedImageError) as exc:
        raise InvalidArgument(field, f"{path} is not an image ({exc})") from None
