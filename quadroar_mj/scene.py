"""Scenes: what surrounds the swimmer. Free space, or no-slip plane walls that it can touch.

A scene is a frozen object that owns its boundaries: ``walls`` (rows n1, n2, n3, offset: the fluid is
where n . X > offset, n the unit normal pointing into the fluid) for the fluid models, and ``mjcf()``
(the MJCF text of the scene, lights, cameras and wall geoms) for the MuJoCo backend and the renderer.

Two ways to name one (scenario key ``scene``):

- by name: the files ``models/scene*.xml`` (``scene.xml`` is "free", ``scene_<name>.xml`` is <name>);
  their walls are the plane geoms named ``wall*`` (class "wall" of models/walls.xml). A new file there is
  a new scene, with nothing else to edit (``NAMES``).
- in YAML: ``{walls: [{point: [15, 0, 0], normal: [-1, 0, 0]}, ...]}`` (any number of planes) and/or
  ``{box: {center: [0, 0, 0], half_size: [18, 18, 18]}}`` (six walls facing inwards).
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib
import re
from xml.sax.saxutils import quoteattr

import numpy as np

from . import checks, paths
from .checks import ParameterError

_PREFIX = "scene"


def _discover() -> dict[str, str]:
    """Scene names -> file names, from models/scene*.xml."""
    found = {}
    for path in sorted(paths.MODELS.glob(f"{_PREFIX}*.xml")):
        stem = path.stem
        name = "free" if stem == _PREFIX else stem.removeprefix(f"{_PREFIX}_")
        if name and (stem == _PREFIX or stem.startswith(f"{_PREFIX}_")):
            found[name] = path.name
    return found


#: The named scenes: name -> file in models/ ("free" first).
FILES: dict[str, str] = dict(sorted(_discover().items(), key=lambda kv: kv[0] != "free"))
NAMES: tuple[str, ...] = tuple(FILES)

#: Plane geoms of a YAML scene: half size of the drawn square and the grid spacing the renderer uses.
_PLANE_SIZE = (40.0, 40.0, 5.0)


@dataclasses.dataclass(frozen=True)
class Wall:
    """A no-slip plane through ``point``, the fluid on the side ``normal`` points to (unit)."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    size: tuple[float, float, float] = dataclasses.field(default=_PLANE_SIZE, compare=False)  # drawing only

    def __post_init__(self):
        """Checked here; errors name the key relative to the wall (``point``, ``normal``)."""
        object.__setattr__(self, "point", tuple(checks.vector("point", self.point, 3).tolist()))
        object.__setattr__(self, "normal", tuple(checks.direction("normal", self.normal).tolist()))

    @property
    def row(self) -> list[float]:
        n = np.array(self.normal)
        return [*self.normal, float(n @ np.array(self.point))]


def box_walls(center, half_size) -> tuple[Wall, ...]:
    """The six walls of the box |X_i - center_i| < half_size_i, facing inwards."""
    c, h = checks.vector("center", center, 3), checks.vector("half_size", half_size, 3)
    if not (h > 0).all():
        raise ParameterError("half_size", f"expected three positive numbers, got {h.tolist()!r}")
    walls = []
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        size = (float(h[others[0]]), float(h[others[1]]), 6.0)
        for sign in (1.0, -1.0):
            point = c.copy()
            point[axis] += sign * h[axis]
            normal = np.zeros(3)
            normal[axis] = -sign
            walls.append(Wall(tuple(point), tuple(normal), size))
    return tuple(walls)


@dataclasses.dataclass(frozen=True)
class Scene:
    """Free space, a named scene of models/, or walls given in a scenario (module docstring)."""

    name: str = "free"  # a NAMES entry, or "custom" for walls given in YAML
    custom: tuple[Wall, ...] = ()

    def __post_init__(self):
        if self.custom and self.name != "custom":
            raise ParameterError("scene", "a scene with walls given in YAML is named 'custom'")
        if not self.custom:
            checks.choice("scene", self.name, NAMES)

    @property
    def has_walls(self) -> bool:
        return len(self.walls) > 0

    @property
    def walls(self) -> np.ndarray:
        """(n, 4) rows (n1, n2, n3, offset), read-only."""
        if self.custom:
            rows = np.array([w.row for w in self.custom], dtype=float)
            rows.flags.writeable = False
            return rows
        return _named_walls(self.name)

    @property
    def boundaries(self):
        """The walls as walls.Boundaries (clearances of the disks), or None in free space."""
        from .walls import Boundaries

        return Boundaries(self.walls) if self.has_walls else None

    def mjcf(self, folder: str | None = None) -> str:
        """The scene as MJCF text (it includes the swimmer's models/quadroar.xml); folder: where its
        included files are named (default: models/, absolute)."""
        if not self.custom:
            return (paths.MODELS / FILES[self.name]).read_text()
        geoms = "\n".join(
            f'    <geom name="wall{k}" class="wall" pos="{_xyz(w.point)}" zaxis="{_xyz(w.normal)}" '
            f'size="{_xyz(w.size)}"/>'
            for k, w in enumerate(self.custom)
        )
        folder = pathlib.Path(str(paths.MODELS) if folder is None else folder)
        base = quoteattr(str(folder / FILES["free"]))
        walls = quoteattr(str(folder / "walls.xml"))
        return (
            f'<mujoco model="quadroar custom scene">\n  <include file={base}/>\n  <include file={walls}/>\n'
            f"  <worldbody>\n{geoms}\n  </worldbody>\n</mujoco>\n"
        )

    def spec(self):
        """A fresh mujoco.MjSpec of the scene."""
        if not self.custom:
            return read_spec(paths.MODELS / FILES[self.name])
        return _parse(self.mjcf(folder=""))

    def to_data(self):
        """The scenario value that names this scene (a name, or the walls as a mapping)."""
        if not self.custom:
            return self.name
        return {"walls": [{"point": list(w.point), "normal": list(w.normal)} for w in self.custom]}

    def __str__(self):
        return self.name if not self.custom else f"custom ({len(self.custom)} walls)"


def compile_spec(spec):
    """spec.compile(), with no Python passive callback installed (MuJoCo cannot compile under one)."""
    import mujoco

    previous = mujoco.get_mjcb_passive()
    mujoco.set_mjcb_passive(None)
    try:
        return spec.compile()
    finally:
        mujoco.set_mjcb_passive(previous)


_PLUGIN = re.compile(r"\s*<extension>.*?</extension>", re.S)


def read_spec(path):
    """The MjSpec of a model file of models/, read without its fluid plugin declaration (the
    ``<extension>`` block that declares quadroar.lowre for other MuJoCo hosts): the package attaches the
    run's own fluid (mj.build), and reads its files without the plugin's library. Included files are
    read the same way."""
    return _parse(pathlib.Path(path).read_text(), pathlib.Path(path).parent)


def _parse(text: str, folder=paths.MODELS):
    """An MjSpec of MJCF text whose included files are those of folder (named without their folder),
    all without their quadroar.lowre declarations."""
    import mujoco

    files = {f.name: _PLUGIN.sub("", f.read_text()).encode() for f in pathlib.Path(folder).glob("*.xml")}
    return mujoco.MjSpec.from_string(_PLUGIN.sub("", text), include=files)


def _xyz(v) -> str:
    return " ".join(repr(float(x)) for x in v)


@functools.cache
def _named_walls(name: str) -> np.ndarray:
    """The wall rows of a named scene, compiled once per process (they do not depend on the swimmer)."""

    walls = walls_of(compile_spec(read_spec(paths.MODELS / FILES[name])))
    walls.flags.writeable = False
    return walls


def walls_of(model) -> np.ndarray:
    """The plane walls of a compiled MuJoCo scene: rows (n, offset) of the plane geoms named wall*, n their
    z axis (pointing into the fluid)."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rows = []
    for i in range(model.ngeom):
        if model.geom(i).name.startswith("wall") and model.geom_type[i] == mujoco.mjtGeom.mjGEOM_PLANE:
            n = data.geom_xmat[i].reshape(3, 3)[:, 2]
            rows.append([*n, float(n @ data.geom_xpos[i])])
    return np.array(rows, dtype=float).reshape(-1, 4)


FREE = Scene()
