"""Worlds from the files robots already have: Gazebo SDF worlds and ROS ``map_server`` occupancy maps.

Each returns ``(World, WorldImport)``: the 2-D world (obstacles in metres, world frame) and what else the file
held -- dropped (not at the robot's heights), missing (may stand in its plane, not imported) and notes, each with
the reason: nothing is dropped silently, and what is missing is refused in sound mode unless allowed.

* **SDF** (``.sdf`` / ``.world``, parsed with the standard library's XML parser): every ``<collision>``
  of every static ``<model>``, at the composed 3-D pose parent model ∘ model ∘ link ∘ collision (x y z roll
  pitch yaw), cut at the robot's plane (:class:`~rawsafe.io.meshes.Heights`: the sensor's height, the ground
  clearance, the robot's height): a ``<box>`` (a rotated rectangle; tilted, cut as a mesh), a ``<cylinder>`` (a
  disc), a ``<sphere>`` (a disc, its widest within the robot's heights), a ``<mesh>`` (STL, OBJ, COLLADA: cut
  into polygons, :mod:`rawsafe.io.meshes`); geometry wholly below the clearance (floors, slabs) or above the
  robot (ceilings) and ground planes are dropped.  Nested models compose with their parent and inherit its
  ``<static>`` unless they state their own; ``<include>`` is resolved (``model://NAME`` in the model path, or a
  file path) and placed at its own pose and name; a mesh's ``model://`` or relative URI likewise.  The
  ``<state>`` block Gazebo writes when it saves a world is not read (its models are the world's, at the poses
  Gazebo saved).  Missing: non-static models, includes and meshes that do not resolve or cannot be read, other
  geometry (heightmaps, polylines, ...), tilted cylinders, poses relative to a named frame, geometry the lidar
  cannot see (in the robot's heights, not at the sensor's) or sees narrower than it reaches.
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

import importlib.util
import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..core.episode import MAX_WORLD_ITEMS, MAX_WORLD_TEXT
from ..errors import InvalidArgument
from ..world.model import Circle, Obstacle, Polygon, World
from ._cells import rectangles as _rectangles
from .meshes import AREA_TOLERANCE_M2, Cut, Heights, MeshReader, cells_of, cut_mesh

#: map_server's image modes
MAP_MODES = ("trinary", "scale", "raw")
#: models every Gazebo installation resolves itself (model://NAME, or Gazebo Fuel's OpenRobotics copy), and what
#: they hold (when the model path has no copy)
GAZEBO_BUILTINS = {"ground_plane": "Gazebo's ground plane (the floor)", "sun": "Gazebo's sun (a light, no collision)"}
#: a posed geometry whose z axis tilts by less than this (1 - cos tilt) counts as upright
TILT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class WorldImport:
    """What a world file held besides the obstacles imported, each item "what: why".

    ``dropped``: not obstacles at the robot's heights (ground planes, floor slabs, ceilings), counted;
    ``missing``: what may stand in the robot's plane yet is not in the world (an include that does not resolve, a
    mesh that cannot be read, geometry the importer does not handle, a model it cannot place or that may move,
    geometry the lidar cannot see, an obstacle wider in the body's height band than where the lidar cuts it) --
    a certificate on the world holds only if these are absent, so sound mode refuses them unless the user allows
    them (``rawsafe run --allow-missing``), and then states them; ``assumed``: what the user chose to assume (a
    map's unknown cells taken as free), stated with the certificate; ``notes``: what was imported with a change
    (open surfaces at the cut).  ``origins[k]``: where obstacle k came from (when known); ``heights``: where a
    3-D world was cut (None for a map)."""

    dropped: tuple[str, ...] = ()
    missing: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    origins: tuple[str, ...] = ()
    assumed: tuple[str, ...] = ()
    heights: Heights | None = None

    def lacks(self) -> list[str]:
        """What a certificate on the world assumes absent (``missing``, and ``assumed``), counted by reason, as
        at most MAX_WORLD_ITEMS lines of at most MAX_WORLD_TEXT characters (a log header's
        ``assumptions.world``)."""
        lines = skipped_summary([*self.missing, *self.assumed])
        if len(lines) > MAX_WORLD_ITEMS:
            lines = lines[:MAX_WORLD_ITEMS - 1] + [f"{len(lines) - MAX_WORLD_ITEMS + 1} more kinds of things not "
                                                   "imported"]
        return [t if len(t) <= MAX_WORLD_TEXT else t[:MAX_WORLD_TEXT - 3] + "..." for t in lines]

    def origin(self, index: int) -> str:
        return self.origins[index] if 0 <= index < len(self.origins) else f"obstacles[{index}]"


def load_sdf_world(path: str | Path, *, bounds: tuple[float, float, float, float] | None = None,
                   margin: float = 5.0, model_path: Sequence[str | Path] | None = None,
                   heights: Heights | None = None, min_width: float = 0.05) -> tuple[World, WorldImport]:
    """The static collisions of a Gazebo SDF world in the robot's plane (module docstring; ``heights``: where
    the plane is, default :class:`~rawsafe.io.meshes.Heights`; ``min_width``: the side of the cells mesh cuts
    and thinner parts are imported as, the sensor assumption's width);
    returns the world and what else the file held.  ``model_path``: the folders ``<include>`` resolves
    ``model://NAME`` in (default: the world's folder, its ``models`` folder and GAZEBO_MODEL_PATH)."""
    p = Path(path)
    world = _sdf_root(p).find("world")
    if world is None:
        raise InvalidArgument(str(p), "has no <world> element")
    folders = [Path(f) for f in model_path] if model_path is not None else _model_path(p)
    walk = _ModelWalk(p, folders, heights or Heights(), min_width)
    for element in world:         # <state> (poses Gazebo saved with the world) is not read: the models are
        if element.tag == "model":
            walk.model(element, np.eye(4), False, "", p.parent)
        elif element.tag == "include":
            walk.include(element, np.eye(4), False, "", p.parent)
    report = WorldImport(tuple(walk.dropped), tuple(walk.missing), tuple(walk.notes), tuple(walk.origins),
                         heights=walk.heights)
    return World(_bounds(walk.obstacles, bounds, margin, p, report), tuple(walk.obstacles)), report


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


class _Unplaced(Exception):
    """A pose the importer cannot place (relative to a named frame)."""


class _ModelWalk:
    """Models, their nested models and included models, poses composed parent first (4 x 4 transforms),
    ``static`` inherited (a model without its own ``<static>`` is as static as its parent)."""

    def __init__(self, world: Path, folders: list[Path], heights: Heights, min_width: float) -> None:
        self.world, self.folders, self.heights, self.min_width = world, folders, heights, min_width
        self.obstacles: list[Obstacle] = []
        self.origins: list[str] = []
        self.dropped: list[str] = []
        self.missing: list[str] = []
        self.notes: list[str] = []
        self.meshes = MeshReader()
        self.depth = 0

    def model(self, model: ET.Element, parent: np.ndarray, parent_static: bool, prefix: str, folder: Path,
              pose_override: np.ndarray | None = None, static_override: bool | None = None) -> None:
        name = prefix + model.get("name", "?")
        own = model.findtext("static")
        static = static_override if static_override is not None else \
            parent_static if own is None else own.strip().lower() in ("true", "1")
        try:
            pose = parent @ (pose_override if pose_override is not None else _pose(model, self.world, f"model {name}"))
        except _Unplaced as exc:
            self.missing.append(f"model {name}: {exc}")
            return
        links = model.findall("link")
        if not static and any(link.find("collision") is not None for link in links):
            self.missing.append(f"model {name}: not static (it may move; a moving world is --obstacle-speed's)")
            links = []                  # its nested and included models state their own <static> or inherit this
        for link in links:
            lname = f"model {name} link {link.get('name', '?')}"
            try:
                link_pose = pose @ _pose(link, self.world, lname)
            except _Unplaced as exc:
                self.missing.append(f"{lname}: {exc}")
                continue
            for col in link.findall("collision"):
                where = f"{lname} collision {col.get('name', '?')}"
                try:
                    self.collision(col, link_pose @ _pose(col, self.world, where), where, folder)
                except _Unplaced as exc:
                    self.missing.append(f"{where}: {exc}")
        for child in model.findall("model"):
            self.model(child, pose, static, name + "::", folder)
        for inc in model.findall("include"):
            self.include(inc, pose, static, name + "::", folder)

    def collision(self, col: ET.Element, pose: np.ndarray, where: str, folder: Path) -> None:
        geometry = col.find("geometry")
        if geometry is None or not len(geometry):
            self.missing.append(f"{where}: no geometry")
            return
        shape = geometry[0]
        if shape.tag == "mesh":
            cut = self._mesh(shape, pose, where, folder)
        elif shape.tag == "plane":
            normal = _numbers(shape.findtext("normal") or "0 0 1", 3, f"{self.world}: {where} plane normal")
            up = (pose[:3, :3] @ normal)[2] / max(np.linalg.norm(normal), 1e-300)
            if up > 1 - 1e-9 and pose[2, 3] <= self.heights.clearance:
                self.dropped.append(f"{where}: a ground plane")
            else:
                self.missing.append(f"{where}: a plane that is not the ground (planes are not imported)")
            return
        elif shape.tag in ("box", "cylinder", "sphere"):
            cut = _primitive(shape, pose, self.heights, self.world, where, self.min_width)
        else:
            self.missing.append(f"{where}: <{shape.tag}> geometry is not imported")
            return
        if isinstance(cut, str):
            self.missing.append(f"{where}: {cut}")
            return
        if cut.kind in ("below", "above"):
            self.dropped.append(f"{where}: {self.heights.why(cut.kind)}")
            return
        if cut.kind == "unseen":
            self.missing.append(f"{where}: {self.heights.why(cut.kind)}")
            return
        if cut.wider:
            self.missing.append(f"{where} (by {cut.wider:.3g} m^2): wider between {self.heights.clearance:g} and "
                                f"{self.heights.robot:g} m than at the sensor's {self.heights.sensor:g} m (imported at "
                                "its widest; the lidar cannot see it whole)")
        if not cut.narrow and cut.polygons and shape.tag in ("box", "cylinder", "sphere"):
            cut = self._thin_primitive(cut)
        if cut.narrow:
            self.missing.append(f"{where} (by {cut.narrow:.3g} m^2): narrower than the sensor assumption's "
                                f"{self.min_width:g} m at the sensor's height (imported as {self.min_width:g} m cells; "
                                "rays that far apart may miss the real one)")
        if cut.open:
            self.notes.append(f"{where}: an open surface at the sensor's height (imported as the cells its lines "
                              "meet)")
        for v in cut.polygons:
            try:
                self.obstacles.append(v if isinstance(v, Circle) else Polygon(v))
                self.origins.append(where)
            except InvalidArgument as exc:
                self.missing.append(f"{where}: a piece of its outline is not a simple polygon ({exc})")

    def _thin_primitive(self, cut: Cut) -> Cut:
        """A box or disc narrower than min_width as min_width cells (``narrow`` set), when shapely is there to
        cut it (else as it is: the sensor-assumption check then names it)."""
        if len(cut.polygons) != 1:             # a tilted box, cut as a mesh: its narrow parts are measured
            return cut
        (piece,) = cut.polygons
        thin = 2 * piece.radius < self.min_width if isinstance(piece, Circle) else \
            min(np.linalg.norm(piece[1] - piece[0]), np.linalg.norm(piece[2] - piece[1])) < self.min_width
        if not thin or importlib.util.find_spec("shapely") is None:
            return cut
        import shapely

        region = shapely.Point(piece.centre).buffer(piece.radius, 64) if isinstance(piece, Circle) else \
            shapely.Polygon(piece)
        return replace(cells_of(region, self.min_width), wider=cut.wider)

    def _mesh(self, shape: ET.Element, pose: np.ndarray, where: str, folder: Path) -> Cut | str:
        uri = (shape.findtext("uri") or "").strip()
        if shape.find("submesh") is not None:
            return f"mesh {uri}: <submesh> is not imported"
        file = self._mesh_file(uri, folder)
        if isinstance(file, str):
            return f"mesh {uri or '?'}: {file}"
        scale = _numbers(shape.findtext("scale") or "1 1 1", 3, f"{self.world}: {where} mesh scale")
        try:
            mesh = self.meshes.read(file)
        except InvalidArgument as exc:
            return f"mesh {exc}"
        return cut_mesh(mesh, pose @ np.diag([*scale, 1.0]), self.heights, self.min_width)

    def _mesh_file(self, uri: str, folder: Path) -> Path | str:
        if uri.startswith("model://"):
            name, _, rest = uri[len("model://"):].partition("/")
            found = [f / name / rest for f in self.folders if (f / name).is_dir()]
            if not found:
                return f"model {name!r} is not in the model path ({', '.join(map(str, self.folders)) or 'empty'}; " \
                       "rawsafe run --model-path DIR or GAZEBO_MODEL_PATH)"
            return found[0]
        if not uri:
            return "no <uri>"
        file = Path(uri.removeprefix("file://"))
        if file.is_absolute():
            return file
        # a relative URI as Gazebo finds it: beside the model, the world, or under a resource path (the model
        # path's parents, GAZEBO_RESOURCE_PATH)
        resources = [Path(f) for f in os.environ.get("GAZEBO_RESOURCE_PATH", "").split(os.pathsep) if f]
        places = list(dict.fromkeys([folder, self.world.parent, *(f.parent for f in self.folders), *resources]))
        found = [p / file for p in places if (p / file).is_file()]
        return found[0] if found else f"{file} is in none of {', '.join(map(str, places))} (rawsafe run " \
                                      "--model-path DIR, GAZEBO_RESOURCE_PATH)"

    def include(self, inc: ET.Element, parent: np.ndarray, parent_static: bool, prefix: str, folder: Path) -> None:
        uri = (inc.findtext("uri") or "").strip()
        found = self._resolve(uri)
        builtin = _builtin(uri)
        if isinstance(found, str) and builtin:
            self.dropped.append(f"include {uri}: {builtin}")
            return
        if isinstance(found, str):
            self.missing.append(f"include {uri or '?'}: {found}")
            return
        root, model_folder = found
        model = root.find("model")
        if model is None:
            self.missing.append(f"include {uri}: its SDF has no <model>")
            return
        own = inc.findtext("static")
        if inc.findtext("name"):
            model.set("name", inc.findtext("name").strip())
        self.depth += 1
        if self.depth > 16:
            raise InvalidArgument(f"{self.world}: include {uri}", "includes nest more than 16 deep (a cycle?)")
        try:     # an include's <pose> places the model (it replaces the pose in the model's own file)
            placed = _pose(inc if inc.find("pose") is not None else model, self.world, f"include {uri}")
        except _Unplaced as exc:
            self.missing.append(f"include {uri}: {exc}")
        else:
            self.model(model, parent, parent_static, prefix, model_folder, pose_override=placed,
                       static_override=None if own is None else own.strip().lower() in ("true", "1"))
        self.depth -= 1

    def _resolve(self, uri: str) -> tuple[ET.Element, Path] | str:
        """The root element of the model ``uri`` names (model://NAME, file://PATH or a folder) and its folder,
        or why not."""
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
        return _sdf_root(sdf), sdf.parent


def _builtin(uri: str) -> str:
    """What a built-in model's URI holds ("" for any other URI)."""
    name = uri.rstrip("/").rsplit("/", 1)[-1].lower().replace(" ", "_")
    fuel = uri.lower().startswith("https://fuel.gazebosim.org/") and "/openrobotics/models/" in uri.lower()
    return GAZEBO_BUILTINS.get(name, "") if uri.startswith("model://") or fuel else ""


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
                    min_width: float = 0.05, heights: Heights | None = None) -> tuple[World, WorldImport]:
    """A world from a file, by its name: a Gazebo world (.sdf, .world; ``bounds`` its walls, default the
    obstacles' extent grown by 5 m; ``heights`` the plane it is cut at), a ROS map (.yaml; ``unknown`` cells as
    in :func:`load_ros_map`; ``bounds`` crop nothing: a map's walls are its extent) or a rawsafe world (.json).
    Returns (world, what else the file held)."""
    from ..world import world_from_dict

    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in (".sdf", ".world"):
        return load_sdf_world(p, bounds=bounds, model_path=model_path, heights=heights, min_width=min_width)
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
        return world, WorldImport()
    raise InvalidArgument(str(p), "must be a Gazebo world (.sdf, .world), a ROS map (.yaml) or a rawsafe world "
                                  "(.json)")


def skipped_summary(skipped: Sequence[str]) -> list[str]:
    """Items "what: why" counted by reason (the text after the last ": "), most frequent first, with the first
    item for each reason."""
    by_reason: dict[str, list[str]] = {}
    for item in skipped:
        what, _, why = item.rpartition(": ")
        by_reason.setdefault(why or item, []).append(what or item)
    return [f"{len(items)} x {why} (e.g. {items[0]})" if len(items) > 1 else f"{items[0]}: {why}"
            for why, items in sorted(by_reason.items(), key=lambda kv: -len(kv[1]))]


def load_ros_map(path: str | Path, *, unknown: str = "occupied", min_width: float = 0.05
                 ) -> tuple[World, WorldImport]:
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
    notes = () if unknown == "occupied" or not unknown_cells.any() else \
        (f"{int(unknown_cells.sum())} unknown cells: taken as free (unknown='free')",)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    report = WorldImport(assumed=notes)
    return World((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])), tuple(obstacles)), report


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


def _pose(element: ET.Element, path: Path, where: str) -> np.ndarray:
    """The 4 x 4 transform of an element's <pose> x y z roll pitch yaw (SDF: R = Rz(yaw) Ry(pitch) Rx(roll));
    the identity when absent."""
    pose = element.find("pose")
    if pose is None:
        return np.eye(4)
    for attr in ("relative_to", "frame"):
        if pose.get(attr) not in (None, ""):
            raise _Unplaced(f"pose {attr}={pose.get(attr)!r} (a named frame) is not placed by the importer")
    x, y, z, roll, pitch, yaw = _numbers(pose.text or "", 6, f"{path}: {where} pose")
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), \
        math.sin(yaw)
    t = np.eye(4)
    t[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    t[:3, 3] = x, y, z
    return t


def _numbers(text: str, count: int, field: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise InvalidArgument(field, f"must be {count} numbers, got {text!r}") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise InvalidArgument(field, f"must be {count} finite numbers, got {text!r}")
    return np.array(values)


def _primitive(shape: ET.Element, pose: np.ndarray, heights: Heights, path: Path, where: str, min_width: float
               ) -> Cut | str:
    """A box, cylinder or sphere in the plane: upright (z its axis), it is a prism (a box, a cylinder: its cut is
    its outline) or a sphere (cut at S: a disc, widest at its centre's height); a tilted box is cut as a mesh,
    a tilted cylinder is not imported."""
    upright = abs(pose[2, 2] - 1.0) <= TILT_TOLERANCE
    z = pose[2, 3]
    if shape.tag == "box":
        sx, sy, sz = (_positive(v, f"{path}: {where} box size") for v in
                      _numbers(shape.findtext("size") or "", 3, f"{path}: {where} box size"))
        if not upright:
            try:
                import trimesh
            except ImportError:
                return "a box tilted out of the ground plane: cutting it needs the meshes extra " \
                       "(pip install 'rawsafe[meshes]')"
            return cut_mesh(trimesh.creation.box((sx, sy, sz)), pose, heights, min_width)
        kind = heights.classify(z - sz / 2, z + sz / 2)
        half = np.array([[sx, sy], [-sx, sy], [-sx, -sy], [sx, -sy]]) / 2
        return Cut(kind=kind) if kind else Cut((half @ pose[:2, :2].T + pose[:2, 3],))
    radius = _positive(_number_text(shape, "radius", path, where), f"{path}: {where} {shape.tag} radius")
    if shape.tag == "cylinder":
        if not upright:
            return "a cylinder tilted out of the ground plane is not imported"
        length = _positive(_number_text(shape, "length", path, where), f"{path}: {where} cylinder length")
        kind = heights.classify(z - length / 2, z + length / 2)
        return Cut(kind=kind) if kind else Cut((Circle(pose[:2, 3], radius),))
    kind = heights.classify(z - radius, z + radius)
    if kind:
        return Cut(kind=kind)
    at_sensor = math.sqrt(max(radius**2 - (heights.sensor - z) ** 2, 0.0))
    nearest = min(max(z, heights.clearance), heights.robot)          # the band's height where it is widest
    widest = math.sqrt(max(radius**2 - (nearest - z) ** 2, 0.0))
    wider = math.pi * (widest**2 - at_sensor**2)
    if at_sensor <= 0:
        return "a sphere touching the sensor's height at a point"
    return Cut((Circle(pose[:2, 3], widest),), None, wider if wider > AREA_TOLERANCE_M2 else 0.0)


def _number_text(shape: ET.Element, tag: str, path: Path, where: str) -> float:
    try:
        return float(shape.findtext(tag) or "")
    except ValueError:
        raise InvalidArgument(f"{path}: {where} {shape.tag} {tag}", f"must be a number, got "
                                                                  f"{shape.findtext(tag)!r}") from None


def _bounds(obstacles: list[Obstacle], bounds, margin: float, path: Path, report: WorldImport
            ) -> tuple[float, float, float, float]:
    if bounds is not None:
        return tuple(float(b) for b in bounds)
    pts = [o.vertices for o in obstacles if isinstance(o, Polygon)]
    pts += [np.array([o.centre - o.radius, o.centre + o.radius]) for o in obstacles if isinstance(o, Circle)]
    if not pts:
        first = skipped_summary(report.missing or report.dropped)[:1]
        held = f" ({len(report.dropped)} dropped, {len(report.missing)} missing; {first[0]})" if first else ""
        raise InvalidArgument(str(path), f"has no obstacle in the robot's plane{held}: give its walls (rawsafe run "
                                         "--bounds X0 Y0 X1 Y1)")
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
