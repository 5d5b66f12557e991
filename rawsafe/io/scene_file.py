"""Local-frame scene files (JSON) for ``rawsafe filter``.

Format (robot frame, metres; every field but ``obstacles`` and ``goal`` optional)::

    {"footprint": [[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]],
     "obstacles": [[2.0, 0.3], ...],
     "goal": [20.0, 4.0],
     "fov": {"radius": 5.0, "dr": 0.2, "half_angle_deg": 60.0, "dtheta_deg": 1.0}}
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

from ..core.footprint import Footprint
from ..errors import InvalidArgument
from ..filter import LocalScene
from ..filter.grid import FieldOfView

_KNOWN = {"footprint", "obstacles", "goal", "fov", "description"}
_FOV_KNOWN = {"radius", "dr", "half_angle_deg", "dtheta_deg"}


def default_scene_path() -> Path:
    """The embedded default scene (a wall with a gap ahead of the robot)."""
    return Path(str(resources.files("rawsafe") / "data" / "default_scene.json"))


def load_scene(path: str | Path) -> tuple[LocalScene, FieldOfView]:
    """Read a scene file; errors name the file, the field and the value."""
    p = Path(path)
    if p.suffix.lower() != ".json":
        raise InvalidArgument(str(p), "is not a scene file: the name must end in .json")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidArgument(str(p), f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InvalidArgument(str(p), "is not UTF-8 text (a binary file?)") from None
    except json.JSONDecodeError as exc:
        raise InvalidArgument(str(p), f"is not JSON: {exc.msg} at line {exc.lineno}") from None
    try:
        return scene_from_dict(doc)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{p}: {exc.field}", str(exc).split(": ", 1)[-1]) from None


def scene_from_dict(doc: object) -> tuple[LocalScene, FieldOfView]:
    if not isinstance(doc, dict):
        raise InvalidArgument("scene", f"must be a JSON object, got {type(doc).__name__}")
    unknown = set(doc) - _KNOWN
    if unknown:
        raise InvalidArgument(sorted(unknown)[0], f"is not a scene field (known: {', '.join(sorted(_KNOWN))})")
    for key in ("obstacles", "goal"):
        if key not in doc:
            raise InvalidArgument(key, "is missing")
    fov_doc = doc.get("fov", {})
    if not isinstance(fov_doc, dict) or set(fov_doc) - _FOV_KNOWN:
        raise InvalidArgument("fov", f"must be an object with fields {sorted(_FOV_KNOWN)}, got {fov_doc!r}")
    fov = FieldOfView.from_degrees(**fov_doc)
    footprint = Footprint(doc["footprint"]) if "footprint" in doc else Footprint.square(1.0)
    return LocalScene(footprint, doc["obstacles"], fov.grid(), doc["goal"]), fov
