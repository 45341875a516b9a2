"""Builds the compiled MuJoCo model of the insertion scene from robosuite's robot XML.

robosuite supplies the robots, grippers and arena as MJCF; everything task-specific is added with
``mujoco.MjSpec`` here, so compiled models can be cached per structure (shape, peg body, hole body):

* procedural peg/hole objects rigidly mounted in the grippers (``objects.py``);
* the **controller**: per arm, six MuJoCo actuators on a *site transmission with a reference
  site* (a native Cartesian spring-damper, evaluated inside ``mj_step`` at every 2 ms substep, no
  Python on the substep path), with the authors' measured stiffness and settling (below). The
  actuated site is the held object's centre and the reference site its nominal world pose, so a
  grasp offset is compensated by the arm automatically and the object's world pose does not
  change. ``ctrl`` is the target displacement in the reference frame;
* gravity compensation on every robot body (``gravcomp``), robot collisions off (only the two
  objects touch; the arms never reach each other in this task);
* cheap rendering (measured: docs/environment.md, Speed): no MSAA, no headlight, no floor reflection, decimated robot
  visual meshes, 84 x 84 wrist cameras.
"""

from __future__ import annotations

import dataclasses
import pathlib
from functools import lru_cache

import fast_simplification
import mujoco
import numpy as np
import robosuite
import trimesh
from PIL import Image

from auginsert.env import constants as const
from auginsert.env import kinematics, objects

# Cartesian stiffness of each held object along the world axes (x, y = insertion, z), N/m, both
# arms alike as the authors' are. Lateral: their arms measured 4.2 kN/m on x and 0.81 kN/m on z
# out of contact (the authors' code). Insertion: we keep what their env shows in contact, a pre-load of
# ~4 N per mm of target overlap (the authors' code; out of contact their axis reads 18.5 kN/m): two
# alike arms in series, 8 kN/m each.
K_WORLD_N_M = {"peg": (4200.0, 8000.0, 810.0), "hole": (4200.0, 8000.0, 810.0)}
K_ROT_NM_RAD = 400.0
ROT_DAMPING_RATIO = 1.0
# Translational damping, per axis, from the arm's operational-space inertia at the nominal pose
# (the UR5e's joint armature makes it weigh ~194 kg along insertion, ~30 kg on x, ~41 kg on z):
# the overdamped value that settles a step of force to 90 % as fast as the authors' OSC does
# (kp 150 and damping ratio 2 on a decoupled unit mass: 0.70 s, 14 control steps), or critical
# damping where even that is slower (z: 0.81 kN/m on 41 kg settles in 0.87 s at best without
# overshoot; their OSC hides the arm's inertia, a spring-damper on our arm cannot).
AUTHORS_KP = 150.0
AUTHORS_DAMPING_RATIO = 2.0
OBJECT_DENSITY = 100.0
OBJECT_FRICTION = (0.01, 0.3, 0.0001)
VISUAL_DECIMATION = 0.1  # keep at most 10 % of each robot visual mesh's triangles ...
VISUAL_MAX_FACES = 200  # ... and at most this many (llvmpipe is vertex-bound; 84 px images)
VISUAL_CLUSTER_M = 0.004
OBJECT_RGBA = (0.5, 0.5, 0.5, 1.0)
ROBOSUITE_TEXTURES = pathlib.Path(robosuite.__file__).parent / "models" / "assets" / "textures"
ROBOT_PREFIX = ("robot0_", "robot1_")
GRIPPER_PREFIX = ("gripper0_right_", "gripper1_right_")
UR5E_JOINTS = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"
)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Structure:
    """The part of the scene that needs a model rebuild (cached per value).

    Attributes:
        shape: peg/hole cross-section name (``objects.SHAPES``).
        peg_body: peg body name, ``<body>`` or ``<body>-thin``.
        hole_body: hole object body name (never thin).
        clearance_m: hole outline offset per side.
        friction: sliding friction between the objects.
        outline: optional (x, z) points in mm defining ``shape`` as data (a shape that is not
            in ``objects.SHAPES``, e.g. from a config entry).
    """

    shape: str = "key"
    peg_body: str = "cube"
    hole_body: str = "cube"
    clearance_m: float = objects.CLEARANCE_M
    friction: float = OBJECT_FRICTION[0]
    outline: tuple[tuple[float, float], ...] | None = None

    @property
    def shape_spec(self) -> objects.ShapeSpec:
        """What ``objects`` builds the peg and hole from."""
        return self.outline if self.outline is not None else self.shape


def _quat(mat: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, dtype=float).reshape(9))
    return q


@lru_cache(maxsize=256)
def _decimated(path: str, scale: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    loaded = trimesh.load(path, force="mesh", process=False)
    # OBJ files repeat vertices per normal/uv; weld by position so the decimator sees a surface.
    mesh = trimesh.Trimesh(loaded.vertices, loaded.faces, process=True, validate=True)
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    verts = np.asarray(mesh.vertices, dtype=np.float32) * np.asarray(scale, dtype=np.float32)
    faces = np.asarray(mesh.faces, dtype=np.int32)
    target = max(64, min(int(VISUAL_DECIMATION * len(faces)), VISUAL_MAX_FACES))
    if len(faces) > target:
        verts, faces = fast_simplification.simplify(verts, faces, target_reduction=1.0 - target / len(faces))
    if len(faces) > 2 * target:  # quadric decimation stalls on some UR5e parts: cluster them first
        verts, faces = _cluster_vertices(np.asarray(verts), np.asarray(faces), VISUAL_CLUSTER_M)
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int32)


def _cluster_vertices(verts: np.ndarray, faces: np.ndarray, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex-clustering decimation: weld vertices per ``cell_m`` grid cell, drop collapsed faces."""
    _, first, inverse = np.unique(np.floor(verts / cell_m), axis=0, return_index=True, return_inverse=True)
    faces = inverse.reshape(-1)[faces]
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    _, keep = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return verts[first], faces[np.sort(keep)]


def _decimate_visual_meshes(spec: mujoco.MjSpec) -> None:
    visual = {g.meshname for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH and g.contype == 0}
    for mesh in spec.meshes:
        if mesh.name in visual and mesh.file:
            path = mesh.file if mesh.file.startswith("/") else f"{spec.meshdir}/{mesh.file}"
            verts, faces = _decimated(path, tuple(mesh.scale))
            mesh.file = ""
            mesh.scale = [1.0, 1.0, 1.0]
            mesh.uservert = verts.ravel().tolist()
            mesh.userface = faces.ravel().tolist()


def _prepare_robots(spec: mujoco.MjSpec) -> None:
    base_quat = np.empty(4)
    mujoco.mju_euler2Quat(base_quat, np.asarray(const.ROBOT_BASE_EULER), "xyz")
    for arm, prefix in enumerate(ROBOT_PREFIX):
        base = spec.body(prefix + "base")
        base.pos = const.ROBOT_BASES[arm]
        base.quat = base_quat
    for body in spec.bodies:
        if body.name.startswith(ROBOT_PREFIX + GRIPPER_PREFIX):
            body.gravcomp = 1.0
    for geom in spec.geoms:  # nothing but the two objects (added later) ever needs to touch
        geom.contype = 0
        geom.conaffinity = 0


def _add_object(spec: mujoco.MjSpec, name: str, arm: int, geom: objects.ObjectGeometry, friction: float) -> None:
    eef = spec.body(GRIPPER_PREFIX[arm] + "eef")
    body = eef.add_body(name=name, pos=const.MOUNT_POS_EEF, quat=_quat(const.MOUNT_ROT_EEF), gravcomp=1.0)
    for i, prism in enumerate(geom.collision):
        mesh = spec.add_mesh(name=f"{name}_col{i}", uservert=prism.vertices().ravel().tolist())
        body.add_geom(
            name=f"{name}_col{i}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name, group=3,
            contype=2, conaffinity=2, density=OBJECT_DENSITY, friction=[friction, *OBJECT_FRICTION[1:]],
            condim=3, rgba=[0.3, 0.3, 0.8, 1.0],
        )  # fmt: skip
    mat = spec.add_material(name=f"{name}_mat", rgba=OBJECT_RGBA, specular=0.3, shininess=0.3)
    mesh = spec.add_mesh(
        name=f"{name}_vis", uservert=geom.visual_vertices.ravel().tolist(), userface=geom.visual_faces.ravel().tolist()
    )
    body.add_geom(
        name=f"{name}_vis", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name, group=1, contype=0,
        conaffinity=0, density=0.0, material=mat.name,
    )  # fmt: skip
    body.add_site(name=f"{name}_site", size=[0.004, 0.004, 0.004], group=5)


def axial_stiffness(name: str) -> float:
    """Stiffness (N/m) of ``"peg"`` or ``"hole"`` along the insertion axis (world y)."""
    return K_WORLD_N_M[name][1]


def _object_stiffness(name: str, frame: np.ndarray) -> list[float]:
    """Translational stiffness along the object axes (columns of ``frame``, axis-aligned in the world)."""
    return (np.asarray(frame) ** 2).T @ np.asarray(K_WORLD_N_M[name])


def _add_controller(spec: mujoco.MjSpec, name: str, centre: np.ndarray, frame: np.ndarray) -> None:
    spec.worldbody.add_site(name=f"{name}_ref", pos=centre, quat=_quat(frame), size=[0.004] * 3, group=5)
    for axis, kp in enumerate([*_object_stiffness(name, frame), *[K_ROT_NM_RAD] * 3]):
        gear = np.zeros(6)
        gear[axis] = 1.0
        act = spec.add_actuator(
            name=f"{name}_cart{axis}", trntype=mujoco.mjtTrn.mjTRN_SITE, target=f"{name}_site",
            refsite=f"{name}_ref", gear=gear, gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        )  # fmt: skip
        act.gainprm[0] = float(kp)
        act.biasprm[:3] = [0.0, -float(kp), 0.0]  # damping filled in by _set_damping


def nominal_data(m: mujoco.MjModel) -> mujoco.MjData:
    """Data with both objects at their nominal targets (IK from the authors' joint angles)."""
    d = mujoco.MjData(m)
    poses = zip(const.OBJECTS, (const.PEG_CENTRE, const.HOLE_CENTRE), (const.PEG_FRAME, const.HOLE_FRAME), strict=True)
    for arm, (name, centre, frame) in enumerate(poses):
        joints = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{ROBOT_PREFIX[arm]}{j}") for j in UR5E_JOINTS]
        d.qpos[m.jnt_qposadr[joints]] = const.NOMINAL_QPOS[arm]
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{name}_site")
        kinematics.solve_ik(m, d, site, m.jnt_dofadr[joints], centre, frame)
    mujoco.mj_forward(m, d)
    return d


def _set_damping(m: mujoco.MjModel) -> None:
    d = nominal_data(m)
    for name, frame in zip(const.OBJECTS, (const.PEG_FRAME, const.HOLE_FRAME), strict=True):
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{name}_site")
        inertia = kinematics.operational_inertia(m, d, site, frame)
        for axis in range(6):
            act = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{name}_cart{axis}")
            kp = m.actuator_gainprm[act, 0]
            if axis < 3:
                damping = settling_damping(kp, inertia[axis], authors_settle_s())
            else:
                damping = 2.0 * ROT_DAMPING_RATIO * np.sqrt(kp * inertia[axis])
            m.actuator_biasprm[act, 2] = -damping


def settle_time_s(k: float, mass: float, damping: float, fraction: float = 0.9) -> float:
    """Time for ``mass`` on a spring ``k`` with ``damping`` (critical or more) to reach
    ``fraction`` of its final displacement under a constant force (closed-form step response)."""
    disc = max(damping**2 - 4.0 * mass * k, 0.0)
    slow, fast = (damping - np.sqrt(disc)) / (2.0 * mass), (damping + np.sqrt(disc)) / (2.0 * mass)

    def response(t: float) -> float:  # rises monotonically from 0 to 1 (no overshoot)
        if fast - slow < 1e-9 * fast:  # critical
            return 1.0 - (1.0 + slow * t) * np.exp(-slow * t)
        return 1.0 - (fast * np.exp(-slow * t) - slow * np.exp(-fast * t)) / (fast - slow)

    low, high = 0.0, 20.0 / slow
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if response(mid) < fraction else (low, mid)
    return 0.5 * (low + high)


def authors_settle_s() -> float:
    """90 % step-response time of the authors' OSC axis (kp 150, damping ratio 2, unit mass)."""
    return settle_time_s(AUTHORS_KP, 1.0, 2.0 * AUTHORS_DAMPING_RATIO * np.sqrt(AUTHORS_KP))


def settling_damping(k: float, mass: float, settle_s: float) -> float:
    """The damping (N s/m) >= critical with which ``mass`` on ``k`` settles to 90 % in ``settle_s``
    (bisection; settling slows monotonically with damping above critical), or critical damping if
    even that is slower."""
    low = 2.0 * np.sqrt(k * mass)
    if settle_time_s(k, mass, low) >= settle_s:
        return low
    high = low
    while settle_time_s(k, mass, high) < settle_s:
        high *= 2.0
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if settle_time_s(k, mass, mid) < settle_s else (low, mid)
    return 0.5 * (low + high)


def _wrist_camera_quat(up_sign: float) -> np.ndarray:
    """Camera orientation in the eef frame: looking along the approach axis, pitched toward it."""
    pitch = np.radians(const.WRIST_CAMERA_PITCH_DEG)
    forward = np.array([0.0, -np.sin(pitch), np.cos(pitch)])
    up = up_sign * np.array([0.0, np.cos(pitch), np.sin(pitch)])
    return _quat(np.column_stack([np.cross(up, -forward), up, -forward]))  # MuJoCo cameras look along -z


def _add_cameras(spec: mujoco.MjSpec) -> None:
    # Same place on both eef frames (the authors' code: the right camera mirrors the left one: below the
    # left wrist, above the right one); the right one is rolled 180 deg so both images are upright.
    for gripper, cam, up_sign in zip(GRIPPER_PREFIX, const.WRIST_CAMERAS, (-1.0, 1.0), strict=True):
        spec.body(gripper + "eef").add_camera(
            name=cam, pos=const.WRIST_CAMERA_POS_EEF, quat=_wrist_camera_quat(up_sign), fovy=const.WRIST_CAMERA_FOVY_DEG
        )


def _cheap_rendering(spec: mujoco.MjSpec) -> None:
    spec.visual.quality.offsamples = 0
    spec.visual.quality.numquads = 1  # boxes (walls) drawn as 1 quad per face
    spec.geom("floor").size[2] = 1.0  # plane grid spacing: 3 m / 1 m instead of 48 x 48 quads
    spec.visual.headlight.active = 0
    for light in spec.lights:  # fold the headlight into the one scene light (lighting is per vertex)
        light.castshadow = False
        light.ambient = [0.35, 0.35, 0.35]
        light.diffuse = [0.85, 0.85, 0.85]
    for mat in spec.materials:
        mat.reflectance = 0.0
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480


@lru_cache(maxsize=64)
def _texture_bytes(name: str) -> bytes:
    path = ROBOSUITE_TEXTURES / f"{name}.png"
    if not path.exists():
        known = sorted(p.stem for p in ROBOSUITE_TEXTURES.glob("*.png"))
        raise KeyError(f"unknown floor texture {name!r}; robosuite ships: {known}")
    size = (const.FLOOR_TEXTURE_PX, const.FLOOR_TEXTURE_PX)
    return Image.open(path).convert("RGB").resize(size, Image.Resampling.LANCZOS).tobytes()


def _add_floors(spec: mujoco.MjSpec) -> None:
    """One material per floor texture; the floor starts with the canonical one."""
    for name in const.FLOOR_TEXTURES:
        tex = spec.add_texture(
            name=f"floor_{name}", type=mujoco.mjtTexture.mjTEXTURE_2D, width=const.FLOOR_TEXTURE_PX,
            height=const.FLOOR_TEXTURE_PX, nchannel=3,
        )  # fmt: skip
        tex.data = _texture_bytes(name)
        repeat = 1.0 if name in const.FLOOR_SINGLE_REPEAT else 2.0
        mat = spec.add_material(
            name=f"floor_{name}", texrepeat=[repeat, repeat], texuniform=True, reflectance=0.0, shininess=0.0,
            specular=0.0,
        )  # fmt: skip
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    spec.geom("floor").material = f"floor_{const.CANONICAL_FLOOR}"


def build_model(base_xml: str, structure: Structure) -> mujoco.MjModel:
    """Compile the insertion scene for ``structure`` on top of robosuite's ``base_xml``."""
    spec = mujoco.MjSpec.from_string(base_xml)
    spec.option.timestep = const.PHYSICS_DT_S
    # Euler (robosuite's default) is stable for these gains (kv dt / m_eff <= 0.1 on every axis)
    # and ~1 ms per control step cheaper than implicitfast; CG solves our few-contact problems
    # at half the cost of Newton (benchmarks/env_speed.py).
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.solver = mujoco.mjtSolver.mjSOL_CG
    _prepare_robots(spec)
    _decimate_visual_meshes(spec)
    peg = objects.peg_geometry(structure.shape_spec, structure.peg_body)
    hole = objects.hole_geometry(
        structure.shape_spec, structure.hole_body, structure.clearance_m, const.HOLE_OUTLINE_MIRROR_X
    )
    _add_object(spec, "peg", 0, peg, structure.friction)
    _add_object(spec, "hole", 1, hole, structure.friction)
    _add_controller(spec, "peg", const.PEG_CENTRE, const.PEG_FRAME)
    _add_controller(spec, "hole", const.HOLE_CENTRE, const.HOLE_FRAME)
    _add_cameras(spec)
    _add_floors(spec)
    _cheap_rendering(spec)
    model = spec.compile()
    _set_damping(model)
    return model
