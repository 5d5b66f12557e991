"""Worlds from the files robots already have: Gazebo SDF worlds and ROS ``map_server`` occupancy maps.

Both return ``(World, skipped)``: the 2-D world (obstacles in metres, world frame) and a list of what
was not imported, each with the reason -- nothing is dropped silently.

* **SDF** (``.sdf`` / ``.world``, parsed with the standard library's XML parser): every ``<collision>``
  of every static ``<model>`` whose geometry is a ``<box>`` (a rotated rectangle), a ``<cylinder>`` or a
  ``<sphere>`` (a disc), at the composed pose parent model ∘ model ∘ link ∘ collision (x y z roll pitch
  yaw); nested models compose with their parent and inherit its ``<static>`` unless they state their own;
  ``<include>`` is resolved (``model://NAME`` in the model path, or a file path) and placed at its own pose
  and name.  The ``<state>`` block Gazebo writes when it saves a world is not read (its models are the
  world's, at the poses Gazebo saved).  Skipped and reported: non-static models, includes that do not
  resolve, planes, meshes, other geometry, collisions tilted out of the plane (roll or pitch not 0), poses
  relative to a named frame.
* **ROS map** (``map.yaml`` + its image, read with PyYAML and Pillow) as nav2's map_server reads it: the
  shade s in [0, 1] (the mean of the colour channels, 8 or 16 bits, any PGM maxval), occupancy p = 1 - s (s
  with ``negate: 1``), ``mode`` trinary (alpha averaged in), scale (a pixel not fully opaque is unknown) or
  raw (0 free, 1..100 occupied, above unknown); a cell is occupied when p > occupied_thresh, free when
  p < free_thresh, unknown otherwise.  Any other ``mode``, ``negate`` or image kind is refused, naming it.
  Occupied cells -- and unknown ones unless ``unknown="free"`` -- become rectangles (runs
  of cells along each image row, merged with the same run of the rows below), placed by ``resolution`` and
  ``origin`` (x, y, yaw).

The world's bounds (its outer walls) are the map's extent, or for SDF the obstacles' extent grown by
``margin`` unless given.
"""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import InvalidArgument
from ..world.model import Circle, Obstacle, Polygon, World

#: map_server's image modes
MAP_MODES = ("trinary", "scale", "raw")
#: SDF roll / pitch below this (rad) count as 0 (an upright model)
TILT_TOLERANCE_RAD = 1e-9


def load_sdf_world(path: str | Path, *, bounds: tuple[float, float, float, float] | None = None,
                   margin: float = 5.0, model_path: Sequence[str | Path] | None = None) -> tuple[World, list[str]]:
    """The static boxes, cylinders and spheres of a Gazebo SDF world, projected on the ground plane (module
    docstring); returns the world and what was skipped, with why.  ``model_path``: the folders ``<include>``
    resolves ``model://NAME`` in (default: the world's folder, its ``models`` folder and GAZEBO_MODEL_PATH)."""
    p = Path(path)
    world = _sdf_root(p).find("world")
    if world is None:
        raise InvalidArgument(str(p), "has no <world> element")
    folders = [Path(f) for f in model_path] if model_path is not None else _model_path(p)
    obstacles: list[Obstacle] = []
    skipped: list[str] = []
    walk = _ModelWalk(p, folders, obstacles, skipped)
    for element in world:         # <state> (poses Gazebo saved with the world) is not read: the models are
        if element.tag == "model":
            walk.model(element, np.zeros(6), False, "")
        elif element.tag == "include":
            walk.include(element, np.zeros(6), False, "")
    return World(_bounds(obstacles, bounds, margin, p), tuple(obstacles)), skipped


def _sdf_root(path: Path) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise InvalidArgument(str(path), f"cannot be read ({exc.strerror})") from None
    except ET.ParseError as exc:
        raise InvalidArgument(str(path), f"is not SDF (XML) ({exc})") from None
    if root.tag == "world":
        wrapper = ET.Element("sdf")
        wrapper.append(root)
        return wrapper
    return root


def _model_path(world: Path) -> list[Path]:
    env = [Path(f) for f in os.environ.get("GAZEBO_MODEL_PATH", "").split(os.pathsep) if f]
    return [world.parent, world.parent / "models", world.parent.parent / "models", *env]


class _ModelWalk:
    """Models, their nested models and included models, poses composed parent first, ``static`` inherited
    (a model without its own ``<static>`` is as static as its parent)."""

    def __init__(self, world: Path, folders: list[Path], obstacles: list[Obstacle], skipped: list[str]) -> None:
        self.world, self.folders, self.obstacles, self.skipped = world, folders, obstacles, skipped
        self.depth = 0

    def model(self, model: ET.Element, parent: np.ndarray, parent_static: bool, prefix: str,
              pose_override: np.ndarray | None = None, static_override: bool | None = None) -> None:
        name = prefix + model.get("name", "?")
        own = model.findtext("static")
        static = static_override if static_override is not None else \
            parent_static if own is None else own.strip().lower() in ("true", "1")
        pose = _compose(parent, pose_override if pose_override is not None else _pose(model, self.world,
                                                                                         f"model {name}"))
        if not static:
            self.skipped.append(f"model {name}: not static (it may move)")
            return
        for link in model.findall("link"):
            link_pose = _compose(pose, _pose(link, self.world, f"model {name} link {link.get('name', '?')}"))
            for col in link.findall("collision"):
                where = f"model {name} link {link.get('name', '?')} collision {col.get('name', '?')}"
                obstacle, why = _geometry(col.find("geometry"), _compose(link_pose, _pose(col, self.world, where)),
                                          self.world, where)
                if obstacle is None:
                    self.skipped.append(f"{where}: {why}")
                else:
                    self.obstacles.append(obstacle)
        for child in model.findall("model"):
            self.model(child, pose, static, name + "::")
        for inc in model.findall("include"):
            self.include(inc, pose, static, name + "::")

    def include(self, inc: ET.Element, parent: np.ndarray, parent_static: bool, prefix: str) -> None:
        uri = (inc.findtext("uri") or "").strip()
        found = self._resolve(uri)
        if isinstance(found, str):
            self.skipped.append(f"include {uri or '?'}: {found}")
            return
        model = found.find("model")
        if model is None:
            self.skipped.append(f"include {uri}: its SDF has no <model>")
            return
        own = inc.findtext("static")
        if inc.findtext("name"):
            model.set("name", inc.findtext("name").strip())
        self.depth += 1
        if self.depth > 16:
            raise InvalidArgument(f"{self.world}: include {uri}", "includes nest more than 16 deep (a cycle?)")
        # an include's <pose> places the model (it replaces the pose in the model's own file)
        placed = _pose(inc, self.world, f"include {uri}") if inc.find("pose") is not None else \
            _pose(model, self.world, uri)
        self.model(model, parent, parent_static, prefix, pose_override=placed,
                   static_override=None if own is None else own.strip().lower() in ("true", "1"))
        self.depth -= 1

    def _resolve(self, uri: str) -> ET.Element | str:
        """The root element of the model ``uri`` names (model://NAME, file://PATH or a folder), or why not."""
        if uri.startswith("model://"):
            name = uri[len("model://"):].split("/")[0]
            folders = [f / name for f in self.folders if (f / name).is_dir()]
            if not folders:
                return f"model {name!r} is not in the model path ({', '.join(map(str, self.folders)) or 'empty'}; " \
                       "rawsafe run --model-path DIR or GAZEBO_MODEL_PATH)"
            folder = folders[0]
        elif uri:
            folder = Path(uri.removeprefix("file://"))
            folder = folder if folder.is_absolute() else self.world.parent / folder
        else:
            return "no <uri>"
        sdf = folder if folder.is_file() else folder / _model_sdf_name(folder)
        if not sdf.is_file():
            return f"{sdf} does not exist"
        return _sdf_root(sdf)


def _model_sdf_name(folder: Path) -> str:
    """The SDF file a model folder's model.config names (its first <sdf>), else model.sdf."""
    config = folder / "model.config"
    if config.is_file():
        try:
            sdf = ET.parse(config).getroot().findtext("sdf")
        except ET.ParseError:
            sdf = None
        if sdf:
            return sdf.strip()
    return "model.sdf"


def load_world_file(path: str | Path, *, bounds: tuple[float, float, float, float] | None = None,
                    unknown: str = "occupied", model_path: Sequence[str | Path] | None = None,
                    min_width: float = 0.05) -> tuple[World, list[str]]:
    """A world from a file, by its name: a Gazebo world (.sdf, .world; ``bounds`` its walls, default the
    obstacles' extent grown by 5 m), a ROS map (.yaml; ``unknown`` cells as in :func:`load_ros_map`; ``bounds``
    crop nothing: a map's walls are its extent) or a rawsafe world (.json).  Returns (world, skipped)."""
    from ..world import world_from_dict

    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in (".sdf", ".world"):
        return load_sdf_world(p, bounds=bounds, model_path=model_path)
    if suffix in (".yaml", ".yml"):
        if bounds is not None:
            raise InvalidArgument("bounds", f"a ROS map's bounds are its extent; {p} takes none")
        return load_ros_map(p, unknown=unknown, min_width=min_width)
    if suffix == ".json":
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except OSError as exc:
            raise InvalidArgument(str(p), f"cannot be read ({exc.strerror})") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InvalidArgument(str(p), f"is not a JSON world ({type(exc).__name__})") from None
        world = world_from_dict(doc if bounds is None or not isinstance(doc, dict) else {**doc, "bounds": list(bounds)},
                                str(p))
        return world, []
    raise InvalidArgument(str(p), "must be a Gazebo world (.sdf, .world), a ROS map (.yaml) or a rawsafe world "
                                  "(.json)")


def skipped_summary(skipped: list[str]) -> list[str]:
    """What was skipped, counted by reason (the text after the last ": "), most frequent first, with the first
    thing skipped for each reason."""
    by_reason: dict[str, list[str]] = {}
    for item in skipped:
        what, _, why = item.rpartition(": ")
        by_reason.setdefault(why or item, []).append(what or item)
    return [f"{len(items)} x {why} (e.g. {items[0]})" if len(items) > 1 else f"{items[0]}: {why}"
            for why, items in sorted(by_reason.items(), key=lambda kv: -len(kv[1]))]


def load_ros_map(path: str | Path, *, unknown: str = "occupied", min_width: float = 0.05
                 ) -> tuple[World, list[str]]:
    """A ROS ``map_server`` map (the YAML file; its ``image`` relative to it) as a world (module docstring);
    ``unknown`` cells are ``"occupied"`` (the cautious default) or ``"free"``.

    The blocked cells become rectangles at least ``min_width`` (m, the sound mode's sensor assumption) wide
    both ways wherever the cells allow it: with k = ceil(min_width / resolution) cells, every k x k block of
    blocked cells is part of the world, and the blocks along a row merge into one rectangle k cells high
    (rows alike merge further); their union is every blocked cell that lies in such a block.  A blocked cell
    in no such block (a wall thinner than min_width) becomes a rectangle of its own run, which the sensor
    assumption check then names.  At resolutions of min_width or coarser every cell is wide enough (k = 1)."""
    from ._ros import read_map_image, read_yaml

    p = Path(path)
    if unknown not in ("occupied", "free"):
        raise InvalidArgument("unknown", f"must be 'occupied' or 'free', got {unknown!r}")
    meta = read_yaml(p)
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise InvalidArgument(f"{p}: {key}", "is missing")
    res = _positive(meta["resolution"], f"{p}: resolution")
    origin = meta["origin"]
    if not (isinstance(origin, list) and len(origin) == 3 and all(_is_number(v) for v in origin)):
        raise InvalidArgument(f"{p}: origin", f"must be [x, y, yaw], got {origin!r}")
    occ_t = _fraction(meta.get("occupied_thresh", 0.65), f"{p}: occupied_thresh")
    free_t = _fraction(meta.get("free_thresh", 0.196), f"{p}: free_thresh")
    if not free_t < occ_t:
        raise InvalidArgument(f"{p}: free_thresh", f"must be below occupied_thresh ({occ_t}), got {free_t}")
    mode = meta.get("mode", "trinary")
    if mode not in MAP_MODES:
        raise InvalidArgument(f"{p}: mode", f"must be one of {list(MAP_MODES)} (map_server's), got {mode!r}")
    negate = meta.get("negate", 0)
    if not (isinstance(negate, bool) or (isinstance(negate, int) and negate in (0, 1))):
        raise InvalidArgument(f"{p}: negate", f"must be 0 or 1 (or false / true), got {negate!r}")
    shade, alpha = read_map_image(p.parent / str(meta["image"]), f"{p}: image")
    occupied, free = _classify(shade, alpha, mode, bool(negate), occ_t, free_t)
    unknown_cells = ~occupied & ~free
    blocked = occupied | unknown_cells if unknown == "occupied" else occupied
    rows, cols = blocked.shape
    x0, y0, yaw = (float(o) for o in origin)
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    obstacles: list[Obstacle] = []
    for top, bottom, j, k in _wide_rectangles(blocked, max(1, math.ceil(min_width / res - 1e-9))):
        y_lo, y_hi = (rows - bottom) * res, (rows - top) * res      # image row 0 is the map's top edge
        box = np.array([[j * res, y_lo], [k * res, y_lo], [k * res, y_hi], [j * res, y_hi]])
        obstacles.append(Polygon(box @ rot.T + [x0, y0]))
    corners = np.array([[0, 0], [cols * res, 0], [cols * res, rows * res], [0, rows * res]]) @ rot.T + [x0, y0]
    skipped = [] if unknown == "occupied" or not unknown_cells.any() else \
        [f"{int(unknown_cells.sum())} unknown cells taken as free (unknown='free')"]
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    return World((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])), tuple(obstacles)), skipped


def _classify(shade: np.ndarray, alpha: np.ndarray | None, mode: str, negate: bool, occ_t: float, free_t: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """(occupied, free) cell masks as nav2's map_server decides them (map_io.cpp), per ``mode``:

    * trinary: the alpha channel (opacity) is averaged in with the colour channels; occupancy
      p = 1 - shade (shade with ``negate``); occupied when p > occupied_thresh, free when p < free_thresh;
    * scale: a pixel that is not fully opaque is unknown; else as trinary, and a p between the thresholds (a
      probability to map_server) is neither free nor occupied here;
    * raw: the value v = round(255 shade) is an occupancy in percent for 0..100, unknown above; rawsafe takes
      0 as free and every value 1..100 as occupied (a cell anyone marked as possibly occupied is not free).
    """
    if mode == "raw":
        v = np.rint(shade * 255.0)
        return (v >= 1) & (v <= 100), v == 0
    if mode == "trinary" and alpha is not None:
        shade = (3 * shade + alpha) / 4                  # map_server: the mean of R, G, B and the alpha value
    occupancy = shade if negate else 1.0 - shade
    occupied, free = occupancy > occ_t, occupancy < free_t
    if mode == "scale" and alpha is not None:
        opaque = alpha >= 1.0
        occupied, free = occupied & opaque, free & opaque
    return occupied, free


def _wide_rectangles(blocked: np.ndarray, k: int) -> list[tuple[int, int, int, int]]:
    """Rectangles (top row, bottom row + 1, first column, last column + 1) whose union is ``blocked``: those of
    the k x k blocks of blocked cells (each at least k cells both ways), then the runs of the cells in none."""
    if k <= 1:
        return _rectangles(blocked)
    rows, cols = blocked.shape
    if rows < k or cols < k:
        return _rectangles(blocked)
    c = np.zeros((rows + 1, cols + 1), dtype=np.int64)
    c[1:, 1:] = np.cumsum(np.cumsum(blocked, axis=0), axis=1)
    starts = (c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]) == k * k      # block at [i, i+k) x [j, j+k)
    d = np.zeros((starts.shape[0] + 1, starts.shape[1] + 1), dtype=np.int64)
    d[1:, 1:] = np.cumsum(np.cumsum(starts, axis=0), axis=1)
    covered = np.zeros_like(blocked)                                            # cells inside some block
    for i in range(rows):
        lo_i, hi_i = max(0, i - k + 1), min(i, starts.shape[0] - 1)
        if hi_i < lo_i:
            continue
        j = np.arange(cols)
        lo_j, hi_j = np.maximum(0, j - k + 1), np.minimum(j, starts.shape[1] - 1)
        ok = hi_j >= lo_j
        s = d[hi_i + 1, hi_j + 1] - d[lo_i, hi_j + 1] - d[hi_i + 1, lo_j] + d[lo_i, lo_j]
        covered[i] = ok & (s > 0)
    wide = [(top, bottom + k - 1, j, j_end + k - 1) for top, bottom, j, j_end in _rectangles(starts)]
    return wide + _rectangles(blocked & ~covered)


def _rectangles(blocked: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Blocked cells as rectangles (top row, bottom row + 1, first column, last column + 1): the runs of each
    row, merged with the same run of the rows below."""
    out, open_runs = [], {}
    for r in range(blocked.shape[0] + 1):
        line = blocked[r] if r < blocked.shape[0] else np.zeros(blocked.shape[1], bool)
        edges = np.flatnonzero(np.diff(np.r_[0, line.astype(np.int8), 0]))
        runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))
        for run in list(open_runs):
            if run not in runs:
                out.append((open_runs.pop(run), r, *run))
        for run in runs:
            open_runs.setdefault(run, r)
    return out


def _pose(element: ET.Element, path: Path, where: str) -> np.ndarray:
    """(x, y, z, roll, pitch, yaw) of an element's <pose> (zeros when absent)."""
    pose = element.find("pose")
    if pose is None:
        return np.zeros(6)
    if pose.get("relative_to") not in (None, ""):
        raise InvalidArgument(f"{path}: {where}", f"pose relative_to={pose.get('relative_to')!r} is not supported")
    try:
        values = [float(v) for v in (pose.text or "").split()]
    except ValueError:
        raise InvalidArgument(f"{path}: {where} pose", f"must be 6 numbers, got {pose.text!r}") from None
    if len(values) != 6 or not all(math.isfinite(v) for v in values):
        raise InvalidArgument(f"{path}: {where} pose", f"must be 6 finite numbers, got {pose.text!r}")
    return np.array(values)


def _compose(parent: np.ndarray, child: np.ndarray) -> np.ndarray:
    """parent ∘ child for upright poses (the tilt is carried so that a tilted result is reported)."""
    c, s = math.cos(parent[5]), math.sin(parent[5])
    x = parent[0] + c * child[0] - s * child[1]
    y = parent[1] + s * child[0] + c * child[1]
    return np.array([x, y, parent[2] + child[2], parent[3] + child[3], parent[4] + child[4], parent[5] + child[5]])


def _geometry(geometry: ET.Element | None, pose: np.ndarray, path: Path, where: str):
    if geometry is None or not len(geometry):
        return None, "no geometry"
    shape = geometry[0]
    if shape.tag in ("plane", "mesh", "heightmap", "polyline", "capsule", "ellipsoid", "image"):
        return None, f"{shape.tag} geometry is not imported"
    if shape.tag not in ("box", "cylinder", "sphere"):
        return None, f"unknown geometry <{shape.tag}>"
    if abs(pose[3]) > TILT_TOLERANCE_RAD or abs(pose[4]) > TILT_TOLERANCE_RAD:
        return None, f"{shape.tag} tilted out of the ground plane (roll {pose[3]:g}, pitch {pose[4]:g})"
    if shape.tag == "box":
        size = (shape.findtext("size") or "").split()
        try:
            sx, sy = (_positive(float(v), f"{path}: {where} box size") for v in size[:2])
        except ValueError:
            raise InvalidArgument(f"{path}: {where} box size", f"must be 3 numbers, got {size!r}") from None
        c, s = math.cos(pose[5]), math.sin(pose[5])
        half = np.array([[sx, sy], [-sx, sy], [-sx, -sy], [sx, -sy]]) / 2
        return Polygon(half @ np.array([[c, -s], [s, c]]).T + pose[:2]), ""
    radius = _positive(_number_text(shape, "radius", path, where), f"{path}: {where} {shape.tag} radius")
    return Circle(pose[:2], radius), ""


def _number_text(shape: ET.Element, tag: str, path: Path, where: str) -> float:
    try:
        return float(shape.findtext(tag) or "")
    except ValueError:
        raise InvalidArgument(f"{path}: {where} {shape.tag} {tag}", f"must be a number, got "
                                                                  f"{shape.findtext(tag)!r}") from None


def _bounds(obstacles: list[Obstacle], bounds, margin: float, path: Path) -> tuple[float, float, float, float]:
    if bounds is not None:
        return tuple(float(b) for b in bounds)
    pts = [o.vertices for o in obstacles if isinstance(o, Polygon)]
    pts += [np.array([o.centre - o.radius, o.centre + o.radius]) for o in obstacles if isinstance(o, Circle)]
    if not pts:
        raise InvalidArgument(str(path), "has no obstacle to import: give its bounds (rawsafe run --bounds X0 Y0 X1 "
                                         "Y1)")
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _positive(v: object, field: str) -> float:
    if not _is_number(v) or not v > 0:
        raise InvalidArgument(field, f"must be a positive number, got {v!r}")
    return float(v)


def _fraction(v: object, field: str) -> float:
    if not _is_number(v) or not 0 <= v <= 1:
        raise InvalidArgument(field, f"must be a number in [0, 1], got {v!r}")
    return float(v)
