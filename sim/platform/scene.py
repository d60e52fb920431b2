"""The training scene: field floor, grid and regions, the gantry with its camera and rope, a robot.

:func:`build_scene_mjcf` takes a robot's MJCF (the humanoid's
:func:`gaitcore.sim.humanoid.robot.build_robot_mjcf`, or :func:`standin_robot_mjcf` for
tests that need no walking) and adds the world around it:

* the floor, with the 17 cm grid, the boundary ring (red: danger), the target region
  (yellow), the target line (blue) and the start cell (green) drawn as thin visual-only
  geoms, so they are seen by every camera and touched by nothing;
* the gantry of paper 000, Fig. 4: a 243 x 124 x 85 cm frame around the field, a bridge
  sliding along x, a carriage sliding along y on the bridge, and a vertical rod sliding
  along z in the carriage.  Each slide has a velocity actuator (the platform commands
  velocities, eq. 11-13).  The rod carries the down-looking camera ``gantry_cam`` and the
  rope anchors;
* the rope: two strands (spatial tendons) from anchors on the rod to the sides of the
  robot's head, each with an upper length limit.  Below the limit they exert nothing (slack
  while the robot walks); at the limit they hold, so a falling robot is caught and a rising
  gantry lifts it; hanging, the pair keeps the robot's heading.

The gantry's slide positions are the camera's world coordinates (the joints' ``ref`` values
are set so), and the gantry's degrees of freedom and actuators come after the robot's, so
the robot's indices are the same as in its own model.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from gaitcore.sim.platform.field import DEFAULT_FIELD, FieldConfig

__all__ = ["GantryConfig", "DEFAULT_GANTRY", "build_scene_mjcf",
           "standin_robot_mjcf", "SceneHandles", "ROPE_GROUP"]


@dataclass(frozen=True)
class GantryConfig:
    """Dimensions and drives of the 3-axis gantry.

    Parameters
    ----------
    frame_length, frame_width, frame_height : float
        Outer size of the frame (m), centred on the field.  Paper: 2.43 x 1.24 x 0.85 m; our
        frame is taller (1.2 m) because the camera must rise to ~1 m to lift the 56 cm robot
        clear of the floor on its rope, and the bridge must stay above the camera.
    z_min, z_max : float
        Travel of the camera height (m).
    rope_length : float
        Anchor-to-head length at which the rope goes taut (m).
    kv : float
        Velocity-actuator gain of each slide (N per m/s).
    armature : float
        Reflected inertia of each slide drive (kg); it also keeps the velocity loop stable
        at a 2 ms physics step.
    v_max : float
        Largest commanded slide speed (m/s), the actuators' control range.
    force_max : float
        Largest drive force of each slide (N); the z drive must carry the robot.
    """

    frame_length: float = 2.43
    frame_width: float = 1.24
    frame_height: float = 1.2
    z_min: float = 0.45
    z_max: float = 1.12
    rope_length: float = 0.34
    kv: float = 2000.0
    armature: float = 5.0
    v_max: float = 0.6
    force_max: float = 400.0

    def __post_init__(self):
        for name in ("frame_length", "frame_width", "frame_height", "rope_length", "kv",
                     "armature", "v_max", "force_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"GantryConfig.{name} must be finite and > 0, got {v!r}")
        if not (0 < self.z_min < self.z_max < self.frame_height):
            raise ValueError(f"GantryConfig needs 0 < z_min < z_max < frame_height (the bridge "
                             f"rides above the camera), got z_min={self.z_min}, "
                             f"z_max={self.z_max}, frame_height={self.frame_height}")


DEFAULT_GANTRY = GantryConfig()

_ROPE_ANCHOR_BELOW_CAMERA = 0.01
_STRAND_HALF_SPACING = 0.035
_STRAND_DROP = 0.02  # attach points on the head, this far below the marker
#: Tendon group of the rope (hidden from the tracking camera).
ROPE_GROUP = 3
_VISUAL = dict(contype="0", conaffinity="0", group="0", mass="0")


def _f(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _sub(parent: ET.Element, tag: str, **attrs) -> ET.Element:
    return ET.SubElement(parent, tag, {k: str(v) for k, v in attrs.items()})


def _section(root: ET.Element, tag: str) -> ET.Element:
    found = root.find(tag)
    return found if found is not None else _sub(root, tag)


def standin_robot_mjcf(height: float = 0.56, mass: float = 5.0,
                       marker_radius: float = 0.025) -> str:
    """A stand-in robot: one capsule on a free joint with the real robot's names.

    It has the free root body ``torso`` (a capsule on a sole as large as both of the
    robot's feet, so it stands), the site and blue geom ``head_marker`` on top and an
    ``imu`` site, and no actuators, so the platform and tracking can be tested with scripted
    motion, without a walking robot.
    """
    r = 0.05
    return f"""<mujoco model="standin">
  <compiler angle="radian"/>
  <option timestep="0.002"/>
  <worldbody>
    <body name="torso" pos="0 0 0">
      <freejoint name="root"/>
      <geom name="standin_body" type="capsule" fromto="0 0 {r + 0.02:.4g} 0 0 {height - r - 0.03:.4g}"
            size="{r}" mass="{0.8 * mass}" rgba="0.7 0.7 0.7 1" contype="2" conaffinity="1"/>
      <geom name="standin_feet" type="box" pos="0 0 0.01" size="0.065 0.08 0.01"
            mass="{0.2 * mass}" rgba="0.5 0.5 0.5 1" contype="2" conaffinity="1"/>
      <geom name="head_marker" type="sphere" pos="0 0 {height - marker_radius:.4g}"
            size="{marker_radius}" mass="0" rgba="0.1 0.2 0.95 1" contype="0" conaffinity="0"/>
      <site name="head_marker" pos="0 0 {height - marker_radius:.4g}" size="0.005"/>
      <site name="imu" pos="0 0 {height / 2:.4g}" size="0.005"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 0 0 1 0 0 0"/>
  </keyframe>
</mujoco>
"""


def _has_floor(worldbody: ET.Element) -> bool:
    return any(g.get("type") == "plane" for g in worldbody.findall("geom"))


def _add_field(asset: ET.Element, world: ET.Element, field: FieldConfig) -> None:
    _sub(asset, "texture", name="field_groundplane", type="2d", builtin="checker",
         rgb1="0.32 0.34 0.36", rgb2="0.29 0.31 0.33", width="256", height="256")
    _sub(asset, "material", name="field_ground", texture="field_groundplane",
         texrepeat="8 8", texuniform="true", reflectance="0.05")
    if not _has_floor(world):
        _sub(world, "geom", name="floor", type="plane", size="4 3 0.05",
             pos=_f(field.length / 2, field.width / 2, 0), material="field_ground",
             condim="3", friction="1 0.005 0.0001")
    L, W, c = field.length, field.width, field.cell
    lift = 0.0004  # above the floor, so the patches are drawn over it, not z-fighting
    _sub(world, "geom", name="field_mat", type="box", size=_f(L / 2, W / 2, 0.0001),
         pos=_f(L / 2, W / 2, lift * 0.5), rgba="0.82 0.82 0.78 1", **_VISUAL)
    # Boundary ring: danger everywhere except the target band past the target line.
    ring = [(0, L, 0, c), (0, L, W - c, W), (0, c, c, W - c), (L - c, L, c, W - c)]
    for k, (x0, x1, y0, y1) in enumerate(ring):
        _sub(world, "geom", name=f"field_boundary{k}", type="box",
             size=_f((x1 - x0) / 2, (y1 - y0) / 2, 0.0001),
             pos=_f((x0 + x1) / 2, (y0 + y1) / 2, lift), rgba="0.85 0.25 0.2 1", **_VISUAL)
    lo, hi = field.target_y
    tx = field.target_line_x
    _sub(world, "geom", name="field_target", type="box",
         size=_f((L - tx) / 2, (hi - lo) / 2, 0.0001),
         pos=_f((L + tx) / 2, (lo + hi) / 2, 1.5 * lift), rgba="0.95 0.8 0.15 1", **_VISUAL)
    _sub(world, "geom", name="field_target_line", type="box", size=_f(0.004, W / 2, 0.0001),
         pos=_f(tx, W / 2, 2.5 * lift), rgba="0.5 0.1 0.55 1", **_VISUAL)
    sx, sy = field.start
    ix, iy = field.cell_of(sx, sy)
    _sub(world, "geom", name="field_start", type="box", size=_f(c / 2, c / 2, 0.0001),
         pos=_f((ix + 0.5) * c, (iy + 0.5) * c, 1.5 * lift), rgba="0.25 0.75 0.3 1",
         **_VISUAL)
    # The 17 cm grid, as thin dark lines over everything else.
    for i in range(field.n_cells_x + 1):
        _sub(world, "geom", name=f"field_grid_x{i}", type="box", size=_f(0.002, W / 2, 0.0001),
             pos=_f(i * c, W / 2, 2 * lift), rgba="0.1 0.1 0.1 1", **_VISUAL)
    for j in range(field.n_cells_y + 1):
        _sub(world, "geom", name=f"field_grid_y{j}", type="box", size=_f(L / 2, 0.002, 0.0001),
             pos=_f(L / 2, j * c, 2 * lift), rgba="0.1 0.1 0.1 1", **_VISUAL)


def _add_gantry(default: ET.Element, world: ET.Element, tendon: ET.Element,
                actuator: ET.Element, field: FieldConfig, g: GantryConfig,
                z_start: float) -> None:
    cls = _sub(default, "default", **{"class": "gantry"})
    _sub(cls, "geom", contype="0", conaffinity="0", group="0", rgba="0.55 0.57 0.6 1")
    _sub(cls, "joint", type="slide", armature=_f(g.armature), damping="1", limited="true")
    _sub(cls, "velocity", kv=_f(g.kv), ctrlrange=_f(-g.v_max, g.v_max),
         forcerange=_f(-g.force_max, g.force_max), ctrllimited="true", forcelimited="true")

    cx, cy = field.length / 2, field.width / 2
    hx, hy, H = g.frame_length / 2, g.frame_width / 2, g.frame_height
    post = 0.02
    for k, (sx, sy) in enumerate(((-1, -1), (-1, 1), (1, -1), (1, 1))):
        _sub(world, "geom", name=f"gantry_post{k}", type="box", size=_f(post, post, H / 2),
             pos=_f(cx + sx * hx, cy + sy * hy, H / 2), **{"class": "gantry"})
    for k, sy in enumerate((-1, 1)):
        _sub(world, "geom", name=f"gantry_rail{k}", type="box", size=_f(hx, post, post),
             pos=_f(cx, cy + sy * hy, H), **{"class": "gantry"})

    sx, sy = field.start
    bridge = _sub(world, "body", name="gantry_bridge", pos=_f(sx, 0, 0), gravcomp="1")
    _sub(bridge, "joint", name="gantry_x", axis="1 0 0", ref=_f(sx),
         range=_f(cx - hx + 0.05, cx + hx - 0.05), **{"class": "gantry"})
    _sub(bridge, "geom", name="gantry_bridge", type="box", size=_f(0.025, hy, 0.02),
         pos=_f(0, cy, H + 0.04), mass="2", **{"class": "gantry"})

    carriage = _sub(bridge, "body", name="gantry_carriage", pos=_f(0, sy, 0), gravcomp="1")
    _sub(carriage, "joint", name="gantry_y", axis="0 1 0", ref=_f(sy),
         range=_f(cy - hy + 0.05, cy + hy - 0.05), **{"class": "gantry"})
    _sub(carriage, "geom", name="gantry_carriage", type="box", size=_f(0.05, 0.05, 0.03),
         pos=_f(0, 0, H + 0.09), mass="1", **{"class": "gantry"})

    rod = _sub(carriage, "body", name="gantry_rod", pos=_f(0, 0, z_start), gravcomp="1")
    _sub(rod, "joint", name="gantry_z", axis="0 0 1", ref=_f(z_start),
         range=_f(g.z_min, g.z_max), **{"class": "gantry"})
    rod_len = 0.6
    _sub(rod, "geom", name="gantry_rod", type="cylinder", size=_f(0.008, rod_len / 2),
         pos=_f(0, 0, 0.03 + rod_len / 2), mass="0.3", **{"class": "gantry"})
    _sub(rod, "geom", name="gantry_camera_box", type="box", size="0.03 0.03 0.015",
         pos="0 0 0.015", mass="0.1", rgba="0.15 0.15 0.15 1", **{"class": "gantry"})
    # Default camera frame: looks along its -z, image right = +x, image up = +y, so a
    # camera with identity orientation looks straight down with the field's axes.
    _sub(rod, "camera", name="gantry_cam", pos="0 0 0", fovy="60")
    # Two strands (a bifilar hanger): hanging, the pair holds the robot's heading to the
    # gantry's, so it is set down facing +x again.  Their anchors straddle the optical
    # axis, so a hanging robot hangs centred in the image.
    for side, sy in (("left", 1.0), ("right", -1.0)):
        _sub(rod, "site", name=f"gantry_rope_anchor_{side}",
             pos=_f(0, sy * _STRAND_HALF_SPACING, -_ROPE_ANCHOR_BELOW_CAMERA), size="0.004",
             rgba="0.9 0.9 0.9 1")
        # Tendon group ROPE_GROUP: the tracking camera leaves the rope out (seen end-on
        # from 1 cm it would be drawn as a blot over the image; the real one is thin and out
        # of focus that close to the lens), every other view draws it.
        rope = _sub(tendon, "spatial", name=f"gantry_rope_{side}", limited="true",
                    range=_f(0, g.rope_length), width="0.0015", rgba="0.92 0.92 0.85 1",
                    solreflimit="0.01 1", group=str(ROPE_GROUP))
        _sub(rope, "site", site=f"gantry_rope_anchor_{side}")
        _sub(rope, "site", site=f"gantry_rope_attach_{side}")

    for axis in "xyz":
        _sub(actuator, "velocity", name=f"gantry_{axis}", joint=f"gantry_{axis}",
             **{"class": "gantry"})


def _extend_keyframes(root: ET.Element, gantry_qpos: tuple[float, float, float]) -> None:
    keyframe = root.find("keyframe")
    if keyframe is None:
        return
    for key in keyframe.findall("key"):
        for attr, extra in (("qpos", gantry_qpos), ("qvel", (0, 0, 0)), ("ctrl", (0, 0, 0))):
            if key.get(attr) is not None:
                key.set(attr, key.get(attr).strip() + " " + _f(*extra))


def build_scene_mjcf(robot_xml: str, field: FieldConfig = DEFAULT_FIELD,
                     gantry: GantryConfig = DEFAULT_GANTRY,
                     walk_height: float | None = None) -> str:
    """The training scene around ``robot_xml``, as an MJCF string.

    Parameters
    ----------
    robot_xml : str
        A robot MJCF with a free root body ``torso`` and a site ``head_marker``.
    field : FieldConfig
        Field geometry (floor markings, gantry placement).
    gantry : GantryConfig
        Gantry dimensions and drives.
    walk_height : float, optional
        Initial camera height (m); by default the middle of the z travel.
    """
    if not isinstance(field, FieldConfig):
        raise ValueError(f"field must be a FieldConfig, got {type(field).__name__}")
    if not isinstance(gantry, GantryConfig):
        raise ValueError(f"gantry must be a GantryConfig, got {type(gantry).__name__}")
    try:
        root = ET.fromstring(robot_xml)
    except ET.ParseError as exc:
        raise ValueError(f"robot_xml is not valid XML: {exc}") from None
    if root.tag != "mujoco":
        raise ValueError(f"robot_xml must be an MJCF <mujoco> document, got <{root.tag}>")
    if root.find(".//site[@name='head_marker']") is None:
        raise ValueError("robot_xml has no site named 'head_marker' for the rope and camera")
    if root.find("./worldbody/body[@name='torso']") is None:
        raise ValueError("robot_xml has no root body named 'torso'")
    z0 = 0.5 * (gantry.z_min + gantry.z_max) if walk_height is None else float(walk_height)
    if not gantry.z_min <= z0 <= gantry.z_max:
        raise ValueError(f"walk_height must be in [{gantry.z_min}, {gantry.z_max}] m, got {z0}")

    head = next(b for b in root.iter("body") if b.find("site[@name='head_marker']") is not None)
    mx, my, mz = (float(v) for v in head.find("site[@name='head_marker']").get("pos",
                                                                                "0 0 0").split())
    for side, sy in (("left", 1.0), ("right", -1.0)):
        _sub(head, "site", name=f"gantry_rope_attach_{side}",
             pos=_f(mx, my + sy * _STRAND_HALF_SPACING, mz - _STRAND_DROP), size="0.003",
             rgba="0.9 0.9 0.9 1")

    root.set("model", f"training_field_{root.get('model', 'robot')}")
    compiler = _section(root, "compiler")
    compiler.set("angle", "radian")
    visual = _section(root, "visual")
    _sub(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5",
         specular="0.1 0.1 0.1")
    _section(visual, "global").set("offwidth", "1280")
    _section(visual, "global").set("offheight", "960")
    asset = _section(root, "asset")
    default = _section(root, "default")
    world = _section(root, "worldbody")
    tendon = _section(root, "tendon")
    actuator = _section(root, "actuator")

    _sub(world, "light", name="field_light", pos=_f(field.length / 2, field.width / 2, 3),
         dir="0 0 -1", directional="true", diffuse="0.55 0.55 0.55", castshadow="false")
    # Overview: from beyond the long side, high enough to see the whole frame and bridge.
    view_from = np.array([field.length / 2, -1.75, 2.35])
    look_at = np.array([field.length / 2, field.width / 2, 0.35])
    ahead = (look_at - view_from) / np.linalg.norm(look_at - view_from)
    up = np.cross([1.0, 0.0, 0.0], ahead)
    _sub(world, "camera", name="overview", pos=_f(*view_from),
         xyaxes=_f(1, 0, 0, *(-up if up[2] < 0 else up)), fovy="50")
    _add_field(asset, world, field)
    _add_gantry(default, world, tendon, actuator, field, gantry, z0)
    _extend_keyframes(root, (field.start[0], field.start[1], z0))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


class SceneHandles:
    """Named indices into a compiled training scene (no magic numbers elsewhere)."""

    def __init__(self, model: mujoco.MjModel):
        def jid(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        self.model = model
        self.gantry_qpos = np.array([model.jnt_qposadr[jid(f"gantry_{a}")] for a in "xyz"])
        self.gantry_dof = np.array([model.jnt_dofadr[jid(f"gantry_{a}")] for a in "xyz"])
        self.gantry_act = np.array([
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"gantry_{a}")
            for a in "xyz"])
        self.camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "gantry_cam")
        self.marker_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "head_marker")
        marker_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "head_marker")
        if marker_geom < 0:
            raise ValueError("the scene has no geom 'head_marker' (the blue marker)")
        self.marker_radius = float(model.geom_size[marker_geom, 0])
        self.ropes = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON,
                                                 f"gantry_rope_{side}")
                               for side in ("left", "right")])
        self.rope_length = float(model.tendon_range[self.ropes[0], 1])
        self.torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
        fovy = float(model.cam_fovy[self.camera])
        self.camera_fovy = math.radians(fovy)
        root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "root")
        self.root_qpos = int(model.jnt_qposadr[root])
        self.root_dof = int(model.jnt_dofadr[root])

    def camera_pos(self, data: mujoco.MjData) -> np.ndarray:
        return data.cam_xpos[self.camera]

    def marker_pos(self, data: mujoco.MjData) -> np.ndarray:
        return data.site_xpos[self.marker_site]

    def gantry_pos(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.gantry_qpos]

    def rope_tension(self, data: mujoco.MjData) -> float:
        """Force in the rope, both strands (N, >= 0): zero while it is slack."""
        n = data.nefc
        rows = (data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON) & \
            np.isin(data.efc_id[:n], self.ropes)
        return float(data.efc_force[:n][rows].sum())

    def rope_slack(self, data: mujoco.MjData) -> float:
        """How much shorter than its length the tauter strand is (m); <= 0 when taut."""
        return self.rope_length - float(data.ten_length[self.ropes].max())

    def set_gantry(self, data: mujoco.MjData, x: float, y: float, z: float) -> None:
        data.qpos[self.gantry_qpos] = (x, y, z)
        data.qvel[self.gantry_dof] = 0.0

