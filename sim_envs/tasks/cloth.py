"""Deformable objects for the cloth tasks: MuJoCo flex towels and a soft bag, a grasp aid, cloth geometry.

`flex_mjcf(params, dim)` returns MJCF text (a `<mujoco>` root that sim_envs/scene.py merges into the scene):

* towel, `dim=2`: a `flexcomp type="grid"` sheet of count x count vertices, each vertex a body with three
  world-axis slide joints (flexcomp `dof="full"`), held together by edge equality constraints (nearly
  inextensible, as woven cloth) plus a weak bending term (`elasticity elastic2d="bend"`);
* bag, `dim=3`: a tetrahedral flexcomp grid held by softened edge equality constraints (a squashy pouch;
  MuJoCo forbids combining them with `elasticity young`).

Each comes with the grasp aid's inactive `<connect>` equalities, one per (gripper, vertex). The flex uses
contact bit 2: it collides with itself and with the table (whose conaffinity `ClothTask.edit_spec` extends)
but not with the robot, whose finger meshes otherwise snag the sheet.

Grasp aid (a documented simplification, see docs/tasks.md): when a gripper's fingers are closing and
nearly closed (normalised opening below `close_below`) and cloth vertices lie in the box between its
pads, the nearest `max_vertices` of them are attached to the gripper body by `<connect>` constraints;
opening the fingers past `open_above` releases them. Pinching a 4 mm sheet lying on the table between
MuJoCo's convex finger meshes through contact and friction was not attempted (the fingertips would have
to get under the sheet).
The aid's state lives in the env's `data.eq_active` and `model.eq_data` anchors, so it resets with the
physics and keeps no Python state. It runs from `ClothTask.after_physics`, the hook that follows each
control step's physics.

Vertex joints are unnamed in a flexcomp; `name_vertex_joints` names them `<flex>_<i>_{x,y,z}` so that a
task's `sample_state` places the cloth with `{joint: qpos}` entries (a slide joint's qpos is the vertex's
displacement from its compiled position along that world axis).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

from aloha_spec import SIDES
from sim_envs.scene import TABLE_GEOM, arm_prefix, finger_to_gripper, finger_vel_to_gripper
from sim_envs.task import Task

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class FlexParams:
    """Parameters of one flex object. Defaults: the towel (see docs/tasks.md for why each value)."""

    name: str = "towel"
    count: tuple[int, int, int] = (8, 8, 1)
    size: tuple[float, float, float] = (0.24, 0.24, 0.0)  # edge lengths (m); 0 along an unused axis
    pos: tuple[float, float, float] = (0.0, 0.5, 0.0045)  # centre of the compiled (rest) layout
    mass: float = 0.1
    radius: float = 0.004  # vertex / element collision radius (half the cloth thickness)
    young: float = 3e3
    poisson: float = 0.2
    thickness: float = 0.002
    edge_equality: bool = True
    edge_damping: float = 0.01
    # edge constraints stiffer than MuJoCo's default 0.02 s: a dragged towel stretches < 2% instead of 17%
    edge_solref: tuple[float, float] = (0.004, 1.0)
    solref: tuple[float, float] = (0.002, 1.0)  # stiff, critically damped: vertices rest on the table
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    margin: float = 0.002
    friction: float = 1.0
    vertex_damping: float = 0.0  # N s/m on each vertex slide joint: air drag, damps swinging
    selfcollide: str = "auto"
    # Contact bit 2: the cloth collides with itself and the table (whose conaffinity gains bit 2) but not
    # with the robot, whose fingers and links otherwise snag the sheet (the grasp aid does the holding).
    contype: int = 2
    conaffinity: int = 2
    rgba: tuple[float, float, float, float] = (0.85, 0.35, 0.25, 1.0)

    @property
    def nvert(self) -> int:
        return int(np.prod(self.count))


def _f(v) -> str:
    return " ".join(f"{float(a):.6g}" for a in np.atleast_1d(v))


def _spacing(p: FlexParams) -> list[float]:
    return [s / (c - 1) if c > 1 else 0.05 for s, c in zip(p.size, p.count)]


def grasp_eq_name(side: str, obj: str, i: int) -> str:
    return f"grasp_{side}_{obj}_{i}"


def flex_mjcf(p: FlexParams, dim: int) -> str:
    """MJCF document with one flexcomp grid and its (inactive) grasp-aid equalities."""
    edge = (
        f'<edge equality="{"true" if p.edge_equality else "false"}" damping="{p.edge_damping:g}" '
        f'solref="{_f(p.edge_solref)}"/>'
    )
    elastic2d = ' elastic2d="bend"' if dim == 2 else ""
    elastic = (
        f'<elasticity young="{p.young:g}" poisson="{p.poisson:g}" thickness="{p.thickness:g}"{elastic2d}/>'
        if p.young > 0
        else ""
    )
    eqs = "\n".join(
        f'<connect name="{grasp_eq_name(s, p.name, i)}" body1="{arm_prefix(s)}/gripper_link" '
        f'body2="{p.name}_{i}" anchor="0 0 0" active="false" solref="0.01 1"/>'
        for s in SIDES
        for i in range(p.nvert)
    )
    return f"""<mujoco>
  <worldbody>
    <flexcomp name="{p.name}" type="grid" dim="{dim}" count="{_f(p.count)}" spacing="{_f(_spacing(p))}"
              pos="{_f(p.pos)}" radius="{p.radius:g}" mass="{p.mass:g}" rgba="{_f(p.rgba)}">
      {edge}
      {elastic}
      <contact selfcollide="{p.selfcollide}" internal="false" condim="3" friction="{p.friction:g}"
               contype="{p.contype}" conaffinity="{p.conaffinity}"
               solref="{_f(p.solref)}" solimp="{_f(p.solimp)}" margin="{p.margin:g}"/>
    </flexcomp>
  </worldbody>
  <equality>
{eqs}
  </equality>
</mujoco>"""


def merge_mjcf(*docs: str) -> str:
    """Concatenate the sections of several `<mujoco>` documents (flex builders + a task's own MJCF)."""
    root = ET.Element("mujoco")
    for doc in docs:
        for section in ET.fromstring(doc):
            existing = root.find(section.tag)
            if existing is None:
                root.append(section)
            else:
                existing.extend(list(section))
    return ET.tostring(root, encoding="unicode")


def name_vertex_joints(spec: mujoco.MjSpec, prefix: str, nvert: int, damping: float = 0.0) -> None:
    """Name the three slide joints of each flexcomp vertex body `<prefix>_<i>` as `<prefix>_<i>_{x,y,z}`
    (and give them `damping`)."""
    for i in range(nvert):
        body = spec.body(f"{prefix}_{i}")
        if body is None or len(body.joints) != 3:
            raise ValueError(f"flex {prefix!r}: vertex body {prefix}_{i} missing or without 3 slide joints")
        for joint, axis in zip(body.joints, AXES):
            joint.name = f"{prefix}_{i}_{axis}"
            joint.damping = [damping, 0.0, 0.0]  # mujoco 3.8: linear term, then the dampingpoly terms


def rest_positions(p: FlexParams) -> np.ndarray:
    """(N, 3) compiled vertex positions, flexcomp grid order (index = (ix * ny + iy) * nz + iz)."""
    sp = _spacing(p)
    axes = [(np.arange(c) - (c - 1) / 2) * s for c, s in zip(p.count, sp)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return g + np.asarray(p.pos)


def pose_state(p: FlexParams, xy: np.ndarray, yaw: float, z: float | None = None) -> dict[str, np.ndarray]:
    """`sample_state` entries that place the rest layout rotated by yaw about its centre, centred at xy."""
    rest = rest_positions(p)
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = np.asarray(p.pos, dtype=np.float64)
    new = (rest - centre) @ rot.T + np.array([xy[0], xy[1], centre[2] if z is None else z])
    return vertex_state(p.name, new - rest)


def vertex_state(prefix: str, disp: np.ndarray) -> dict[str, np.ndarray]:
    return {f"{prefix}_{i}_{a}": np.array([disp[i, k]]) for i in range(len(disp)) for k, a in enumerate(AXES)}


class FlexHandle:
    """Index lookups for one flex in a compiled model (read-only; holds no simulation state)."""

    def __init__(self, model: mujoco.MjModel, p: FlexParams):
        self.p = p
        self.flex_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, p.name)
        if self.flex_id < 0:
            raise KeyError(f"flex {p.name!r} not in the model")
        self.vadr = int(model.flex_vertadr[self.flex_id])
        self.nvert = int(model.flex_vertnum[self.flex_id])
        if self.nvert != p.nvert:
            raise ValueError(f"flex {p.name!r}: model has {self.nvert} vertices, params say {p.nvert}")
        # flexcomp vertex bodies and our grasp equalities are contiguous, in vertex order
        self.body_ids = model.body(f"{p.name}_0").id + np.arange(self.nvert)
        self.dofadr = model.body_dofadr[self.body_ids].astype(int)
        self.eq_ids = {s: model.eq(grasp_eq_name(s, p.name, 0)).id + np.arange(self.nvert) for s in SIDES}
        self.grippers = {s: model.body(f"{arm_prefix(s)}/gripper_link").id for s in SIDES}
        self.finger_qadr = {s: int(model.joint(f"{arm_prefix(s)}/left_finger").qposadr[0]) for s in SIDES}
        self.finger_dofadr = {s: int(model.joint(f"{arm_prefix(s)}/left_finger").dofadr[0]) for s in SIDES}

    def set_positions(self, model: mujoco.MjModel, data: mujoco.MjData, pos: np.ndarray) -> None:
        """Put the vertices at world positions (N, 3) (zero velocity); call mj_forward after."""
        jadr = model.body_jntadr[self.body_ids]
        qadr = model.jnt_qposadr[jadr][:, None] + np.arange(3)[None]
        data.qpos[qadr] = np.asarray(pos) - model.body_pos[self.body_ids]
        data.qvel[self.dofadr[:, None] + np.arange(3)[None]] = 0.0

    def positions(self, data: mujoco.MjData) -> np.ndarray:
        return data.flexvert_xpos[self.vadr : self.vadr + self.nvert].copy()

    def speeds(self, data: mujoco.MjData) -> np.ndarray:
        """(N,) vertex speeds from the slide-joint velocities."""
        idx = self.dofadr[:, None] + np.arange(3)[None]
        return np.linalg.norm(data.qvel[idx], axis=1)

    def held(self, data: mujoco.MjData, side: str) -> np.ndarray:
        """Indices of vertices the grasp aid attaches to `side`'s gripper."""
        return np.flatnonzero(data.eq_active[self.eq_ids[side]])


@dataclass(frozen=True)
class GraspAid:
    """Attaches cloth vertices to a closed gripper (module docstring); call `update` every control step."""

    close_below: float = 0.35  # normalised finger opening under which the pads count as closed
    open_above: float = 0.5  # opening above which held vertices are released
    region_x: tuple[float, float] = (0.10, 0.175)  # along the fingers, gripper_link frame (m)
    region_y: float = 0.03  # half-width across the pads
    region_z: float = 0.032  # half-height of the pads
    max_vertices: int = 4  # enough to take both layers of a folded corner
    closing_speed: float = 0.1  # normalised opening per second the fingers must be closing at

    def update(self, model: mujoco.MjModel, data: mujoco.MjData, flex: FlexHandle) -> None:
        verts = None
        for side in SIDES:
            opening = float(finger_to_gripper(data.qpos[flex.finger_qadr[side]]))
            closing = float(finger_vel_to_gripper(data.qvel[flex.finger_dofadr[side]])) < -self.closing_speed
            eq = flex.eq_ids[side]
            if opening > self.open_above:
                data.eq_active[eq] = 0
                continue
            # attach only while the pads are closing: a closed gripper swept into cloth does not pick it up
            if opening > self.close_below or not closing or data.eq_active[eq].any():
                continue
            if verts is None:
                verts = flex.positions(data)
            body = flex.grippers[side]
            rot, origin = data.xmat[body].reshape(3, 3), data.xpos[body]
            local = (verts - origin) @ rot
            inside = (
                (local[:, 0] > self.region_x[0])
                & (local[:, 0] < self.region_x[1])
                & (np.abs(local[:, 1]) < self.region_y)
                & (np.abs(local[:, 2]) < self.region_z)
            )
            cand = np.flatnonzero(inside)
            if cand.size == 0:
                continue
            centre = np.array([0.5 * sum(self.region_x), 0.0, 0.0])
            cand = cand[np.argsort(np.linalg.norm(local[cand] - centre, axis=1))][: self.max_vertices]
            for i in cand:
                model.eq_data[eq[i], 0:3] = local[i]  # anchor on the gripper body, its own frame
                model.eq_data[eq[i], 3:6] = 0.0  # the vertex body's origin is the vertex
                data.eq_active[eq[i]] = 1


# --- cloth geometry (pure functions of vertex positions; used by the stage detectors and tested alone) ---


def grid_corners(count: tuple[int, int, int]) -> np.ndarray:
    """Indices of the four corners of a 2-D grid: (-x-y, -x+y, +x+y, +x-y), i.e. around the sheet."""
    nx, ny = count[0], count[1]
    return np.array([0, ny - 1, (nx - 1) * ny + ny - 1, (nx - 1) * ny])


def hull_area(xy: np.ndarray) -> float:
    """Area (m^2) of the convex hull of points (N, 2) (Andrew's monotone chain + shoelace)."""
    pts = np.unique(np.round(np.asarray(xy, dtype=np.float64), 9), axis=0)
    if len(pts) < 3:
        return 0.0

    def chain(points: np.ndarray) -> list[np.ndarray]:
        out: list[np.ndarray] = []
        for q in points:
            while len(out) >= 2:
                a, b = out[-2], out[-1]
                if (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) > 0:
                    break
                out.pop()
            out.append(q)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    hull = np.array(lower[:-1] + upper[:-1])
    x, y = hull[:, 0], hull[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def in_zone(xy: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(N,) bool: points inside the axis-aligned rectangle centre +- half."""
    d = np.abs(np.asarray(xy)[:, :2] - np.asarray(centre)[:2])
    return np.all(d <= np.asarray(half)[:2], axis=1)


def diagonal_fold(pos: np.ndarray, corners: np.ndarray, size: float) -> tuple[bool, int]:
    """Whether the sheet is folded in half along a diagonal, and which corner was brought over (-1: none).

    Folded: one corner lies within 0.2 x edge of its opposite corner (xy) and above it (the layering of
    a fold), while the other two corners still span >= 0.8 x the diagonal (the sheet is spread, not
    bunched up).
    """
    c = pos[corners]
    diag = np.sqrt(2.0) * size
    for k in range(4):
        a, b = c[k], c[(k + 2) % 4]
        o1, o2 = c[(k + 1) % 4], c[(k + 3) % 4]
        close = np.linalg.norm(a[:2] - b[:2]) < 0.2 * size
        on_top = a[2] > b[2] + 0.002
        spread = np.linalg.norm(o1[:2] - o2[:2]) > 0.8 * diag
        if close and on_top and spread:
            return True, k
    return False, -1


def off_table(pos: np.ndarray, height: float = 0.02) -> np.ndarray:
    """(N,) bool: vertices higher than `height` above the table plane z = 0."""
    return np.asarray(pos)[:, 2] > height


class ClothTask(Task):
    """A task with one flex object: builds its MJCF, names its vertex joints, runs the grasp aid.

    Subclasses set `flex_params` (and `flex_dim`), optionally `extra_mjcf()` (zone markers), and write
    `detect(pos, held, reached)`: the stage flags as a pure function of the vertex positions (N, 3) and
    which grippers hold the object, so detectors are testable on constructed states.
    """

    flex_params: ClassVar[FlexParams] = FlexParams()
    flex_dim: ClassVar[int] = 2
    grasp_aid: ClassVar[GraspAid] = GraspAid()

    def extra_mjcf(self) -> str | None:
        return None

    def mjcf(self) -> str:
        docs = [flex_mjcf(self.flex_params, self.flex_dim)]
        extra = self.extra_mjcf()
        return merge_mjcf(*docs, extra) if extra else docs[0]

    def edit_spec(self, spec: mujoco.MjSpec) -> None:
        p = self.flex_params
        name_vertex_joints(spec, p.name, p.nvert, p.vertex_damping)
        table = spec.geom(TABLE_GEOM)
        table.conaffinity = int(table.conaffinity) | self.flex_params.contype

    def flex(self, env: SimEnv) -> FlexHandle:
        return FlexHandle(env.model, self.flex_params)

    def after_physics(self, env: SimEnv) -> None:
        # Once per 50 Hz control step, after physics and before the stage detectors read the state.
        self.grasp_aid.update(env.model, env.data, self.flex(env))

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        flex = self.flex(env)
        held = {s: bool(flex.held(env.data, s).size) for s in SIDES}
        return self.detect(flex.positions(env.data), held, reached)

    def detect(
        self, pos: np.ndarray, held: Mapping[str, bool], reached: Mapping[str, bool]
    ) -> dict[str, bool]:
        raise NotImplementedError(f"{type(self).__name__}.detect")


def fold_diagonally(pos: np.ndarray, count: tuple[int, int, int], lift: float = 0.008) -> np.ndarray:
    """A constructed diagonal fold of a flat n x n grid (tests, docs): every vertex with ix + iy < n - 1
    is mirrored across the anti-diagonal onto its partner and raised by `lift`, so corner 0 lies on
    corner n*n - 1."""
    n = count[0]
    out = np.array(pos, dtype=np.float64)
    for ix in range(n):
        for iy in range(n - 1 - ix):
            out[ix * n + iy] = pos[(n - 1 - iy) * n + (n - 1 - ix)] + np.array([0.0, 0.0, lift])
    return out
