"""Scene spec -> MuJoCo model, through `mujoco.MjSpec`.

Every scene entity owns the MJCF it adds (walls, doors, fixtures, props, robot), and the builder
attaches them to one world. After compilation it resolves names to ids (`SceneIndex`) and writes
the initial state (prop poses, door/drawer/switch joint values, robot pose) into keyframe 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from embodied.paths import ROBOT_XML
from embodied.scene import contact_groups as cg
from embodied.scene.bindings import (
    ArticulationBinding,
    NodeInfo,
    PropBinding,
    RegionBinding,
    RobotBinding,
    SceneIndex,
    SwitchBinding,
)
from embodied.scene.catalog import DOOR_CLASS, fixture_class, prop_class
from embodied.scene.geometry import Articulation, Box, FixtureGeometry, JointKind
from embodied.scene.meshes import mesh_path
from embodied.scene.regions import OPEN_FRACTION_INITIAL, ROOM_DOOR_OPEN_FRACTION, fixture_geometry, fixture_world_z, room_door_frame
from embodied.scene.spec import DoorwaySpec, FixtureSpec, PropSpec, SceneSpec, yaw_to_quat
from embodied.scene.validate import validate_scene

ROOM_FLOOR_RGBA = {
    "kitchen": (0.72, 0.7, 0.64, 1.0),
    "livingroom": (0.62, 0.52, 0.4, 1.0),
    "bedroom": (0.55, 0.6, 0.66, 1.0),
    "bathroom": (0.66, 0.76, 0.78, 1.0),
}
WALL_RGBA = (0.93, 0.92, 0.88, 1.0)
ROBOT_PREFIX = "robot/"
GRASP_WELD_PREFIX = "grasp/"
ROCKER_ON_Q = 0.25  # rad


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulation options. Sleeping lets settled props stop costing time until touched."""

    timestep: float = 0.002
    integrator: str = "implicitfast"
    solver: str = "newton"
    iterations: int = 50
    ls_iterations: int = 20
    sleep: bool = True
    sleep_tolerance: float = 1e-3


@dataclass
class CompiledScene:
    """A compiled scene: the spec it came from, the model, its bindings and its initial state."""

    spec: SceneSpec
    model: mujoco.MjModel
    index: SceneIndex
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)

    def make_data(self) -> mujoco.MjData:
        """Fresh MjData reset to the initial keyframe."""
        data = mujoco.MjData(self.model)
        self.reset(data)
        return data

    def reset(self, data: mujoco.MjData) -> None:
        mujoco.mj_resetDataKeyframe(self.model, data, 0)
        mujoco.mj_forward(self.model, data)


def look_at_xyaxes(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """MuJoCo camera `xyaxes` for a camera at `pos` looking at `target` with world +z up."""
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    return [*right, *up]


def _set_collision(geom: mujoco.MjsGeom, groups: tuple[int, int]) -> None:
    geom.contype, geom.conaffinity = groups


def _add_box(body: mujoco.MjsBody, name: str, box: Box, rgba, groups=cg.STATIC) -> mujoco.MjsGeom:
    g = body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(box.half),
        pos=list(box.center),
        rgba=list(box.rgba or rgba),
    )
    _set_collision(g, groups if box.collide else cg.VISUAL)
    if not box.collide:
        g.group = cg.VISUAL_GROUP
    return g


class _Builder:
    def __init__(self, scene: SceneSpec, physics: PhysicsConfig):
        self.scene = scene
        self.physics = physics
        self.spec = mujoco.MjSpec()
        self.spec.modelname = scene.name
        self.spec.compiler.degree = False  # all angles in radians
        self.excludes: list[tuple[str, str]] = []
        self.nodes: dict[int, NodeInfo] = {}
        # Pending bindings keyed by names, resolved to ids after compile.
        self.regions: list[tuple[int, str, str, str, np.ndarray, np.ndarray]] = []
        self.articulations: list[tuple[int, str, Articulation, str]] = []
        self.switches: list[tuple[int, str]] = []
        self.initial_joint_q: dict[str, float] = {}

    # ---- world -----------------------------------------------------------------------------
    def options(self) -> None:
        o, p = self.spec.option, self.physics
        o.timestep = p.timestep
        o.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{p.integrator.upper()}")
        o.solver = getattr(mujoco.mjtSolver, f"mjSOL_{p.solver.upper()}")
        o.iterations, o.ls_iterations = p.iterations, p.ls_iterations
        if p.sleep:
            o.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
            o.sleep_tolerance = p.sleep_tolerance
        self.spec.visual.quality.shadowsize = 2048
        self.spec.visual.quality.offsamples = 0
        self.spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
        self.spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
        self.spec.visual.headlight.specular = [0.0, 0.0, 0.0]
        self.spec.visual.global_.offwidth = 1920
        self.spec.visual.global_.offheight = 1440
        self.spec.visual.map.znear = 0.01
        self.spec.stat.extent = 8.0

    def floor_and_rooms(self) -> None:
        ext = self.scene.extent()
        cx, cy = ext.center
        wb = self.spec.worldbody
        floor = wb.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            pos=[cx, cy, 0.0],
            size=[ext.width / 2 + 2.0, ext.depth / 2 + 2.0, 2.0],
            rgba=[0.45, 0.45, 0.45, 1.0],
        )
        _set_collision(floor, cg.FLOOR)
        floor.group = cg.HIDDEN_GROUP  # the room tiles below are what is drawn
        for room in self.scene.rooms:
            r = room.rect
            tile = wb.add_geom(
                name=f"{room.class_name}_{room.id}/floor",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[*r.center, 0.001],
                size=[r.width / 2, r.depth / 2, 0.001],
                rgba=list(ROOM_FLOOR_RGBA.get(room.class_name, (0.7, 0.7, 0.7, 1.0))),
            )
            _set_collision(tile, cg.VISUAL)
            tile.group = cg.VISUAL_GROUP
            self.nodes[room.id] = NodeInfo(room.id, room.class_name, "room", "Rooms", frozenset())
            self.nodes[room.floor_id] = NodeInfo(room.floor_id, "floor", "floor", "Floor", frozenset({"SURFACES"}), room_id=room.id)
        for k, d in enumerate(self.scene.doorways):
            half = 0.5 * d.width, 0.06
            hx, hy = half if d.axis == "x" else half[::-1]
            tile = wb.add_geom(
                name=f"doorway_{k}/floor",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[*d.center, 0.001],
                size=[hx, hy, 0.001],
                rgba=[0.6, 0.6, 0.58, 1.0],
            )
            _set_collision(tile, cg.VISUAL)
            tile.group = cg.VISUAL_GROUP
        wb.add_light(
            name="sun",
            type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
            pos=[cx, cy, 6.0],
            dir=[0.3, 0.2, -1.0],
            diffuse=[0.45, 0.45, 0.45],
            specular=[0.05, 0.05, 0.05],
            castshadow=True,
        )
        top = wb.add_camera(name="floorplan", pos=[cx, cy, 10.0], quat=[1, 0, 0, 0])
        top.proj = mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
        top.fovy = ext.depth + 0.4
        eye = np.array([cx, cy - 0.3 * ext.depth, 1.1 * max(ext.width, ext.depth) + 1.0])
        wb.add_camera(name="overview", pos=list(eye), xyaxes=look_at_xyaxes(eye, [cx, cy, 0.0]), fovy=50)

    def walls(self) -> None:
        k = 0
        for wall in self.scene.walls:
            for (x0, y0), (x1, y1) in _cut_doorways(wall.start, wall.end, wall.axis, wall.thickness, self.scene.doorways):
                half_len = 0.5 * math.hypot(x1 - x0, y1 - y0)
                if half_len < 1e-3:
                    continue
                hx = half_len if wall.axis == "x" else 0.5 * wall.thickness
                hy = 0.5 * wall.thickness if wall.axis == "x" else half_len
                g = self.spec.worldbody.add_geom(
                    name=f"wall_{k}",
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    pos=[0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * wall.height],
                    size=[hx, hy, 0.5 * wall.height],
                    rgba=list(WALL_RGBA),
                )
                _set_collision(g, cg.STATIC)
                k += 1

    # ---- fixtures ------------------------------------------------------------------------
    def door(self, doorway: DoorwaySpec) -> None:
        node_id = doorway.door_id
        assert node_id is not None
        into = self.scene.room(doorway.rooms[0] if doorway.opens_into is None else doorway.opens_into).rect
        cx, cy = doorway.center
        yaw, sign = room_door_frame(doorway, into.center)
        geom = DOOR_CLASS.geometry((doorway.width, 0.0, 2.05))
        name = f"door_{node_id}"
        body = self.spec.worldbody.add_body(name=name, pos=[cx, cy, 0.0], quat=list(yaw_to_quat(yaw)))
        self.nodes[node_id] = NodeInfo(node_id, "door", "door", DOOR_CLASS.category, DOOR_CLASS.properties, room_id=doorway.rooms[0])
        is_open = "OPEN" in doorway.door_states
        self._articulated(node_id, name, body, geom, DOOR_CLASS.rgba, is_open, open_sign=sign, fraction=ROOM_DOOR_OPEN_FRACTION)

    def fixture(self, fx: FixtureSpec) -> None:
        cls = fixture_class(fx.class_name)
        geom = fixture_geometry(fx)
        name = f"{fx.class_name}_{fx.id}"
        z = fixture_world_z(self.scene, fx)
        body = self.spec.worldbody.add_body(name=name, pos=[fx.x, fx.y, z], quat=list(yaw_to_quat(fx.yaw)))
        props = frozenset(fx.properties) if fx.properties is not None else cls.properties
        self.nodes[fx.id] = NodeInfo(fx.id, fx.class_name, "fixture", cls.category, props, room_id=fx.room_id)
        for box in geom.boxes:
            _add_box(body, f"{name}/{box.name}", box, cls.rgba)
        for cyl in geom.decorations:
            g = body.add_geom(
                name=f"{name}/{cyl.name}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[cyl.radius, cyl.half_height, 0],
                pos=list(cyl.center),
                rgba=list(cyl.rgba or cls.rgba),
            )
            _set_collision(g, cg.VISUAL)
            g.group = cg.VISUAL_GROUP
        for s in geom.surfaces:
            self.regions.append((fx.id, s.name, "surface", name, np.array(s.center), np.array([*s.half, 0.0])))
        for i in geom.interiors:
            self.regions.append((fx.id, i.name, "interior", name, np.array(i.center), np.array(i.half)))
        self._articulated(fx.id, name, body, geom, cls.rgba, "OPEN" in fx.states)
        if geom.rocker is not None:
            r = geom.rocker
            sw = body.add_body(name=f"{name}/switch", pos=list(r.anchor))
            sw.add_joint(
                name=f"{name}/switch",
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[1, 0, 0],
                range=list(r.range),
                frictionloss=0.03,
                damping=0.002,
                armature=1e-4,
            )
            g = sw.add_geom(
                name=f"{name}/switch",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(r.paddle_half),
                pos=[0.0, r.paddle_half[1] - 0.002, 0.0],
                rgba=[0.85, 0.15, 0.1, 1.0],
                mass=0.01,
            )
            _set_collision(g, cg.STATIC)
            self.excludes.append((name, f"{name}/switch"))
            self.switches.append((fx.id, name))
            self.initial_joint_q[f"{name}/switch"] = ROCKER_ON_Q if "ON" in fx.states else -ROCKER_ON_Q

    def _articulated(
        self, node_id: int, name: str, body, geom: FixtureGeometry, rgba, is_open: bool, open_sign: float = 1.0,
        fraction: float = OPEN_FRACTION_INITIAL,
    ) -> None:  # fmt: skip
        """Jointed parts of a fixture; an open one starts at `fraction` of its travel, in the
        direction `open_sign` (-1 opens a double-acting room door the other way)."""
        for art in geom.articulations:
            part = body.add_body(name=f"{name}/{art.name}", pos=list(art.anchor))
            jtype = mujoco.mjtJoint.mjJNT_HINGE if art.joint == JointKind.HINGE else mujoco.mjtJoint.mjJNT_SLIDE
            friction = 0.6 if art.joint == JointKind.HINGE else 3.0
            part.add_joint(
                name=f"{name}/{art.name}",
                type=jtype,
                axis=list(art.axis),
                range=list(art.range),
                damping=1.5 if art.joint == JointKind.HINGE else 8.0,
                frictionloss=friction,
                armature=0.05,
            )
            for box in art.boxes:
                g = _add_box(part, f"{name}/{art.name}/{box.name}", box, rgba)
                g.density = 300.0
            h = _add_box(part, f"{name}/{art.name}/handle", art.handle, rgba)
            h.density = 300.0
            part.add_site(name=f"{name}/{art.name}/handle", pos=list(art.handle.center), size=[0.01, 0, 0], group=cg.REGION_SITE_GROUP)
            if art.back_handle is not None:
                b = _add_box(part, f"{name}/{art.name}/handle_back", art.back_handle, rgba)
                b.density = 300.0
                part.add_site(
                    name=f"{name}/{art.name}/handle_back", pos=list(art.back_handle.center), size=[0.01, 0, 0], group=cg.REGION_SITE_GROUP
                )
            for i in art.interiors:
                self.regions.append((node_id, i.name, "interior", f"{name}/{art.name}", np.array(i.center), np.array(i.half)))
            self.excludes.append((name, f"{name}/{art.name}"))
            self.articulations.append((node_id, name, art, f"{name}/{art.name}"))
            closed, opened = art.closed, art.open
            travel = open_sign * fraction * (opened - closed)
            self.initial_joint_q[f"{name}/{art.name}"] = closed + travel if is_open else closed

    # ---- props and robot -----------------------------------------------------------------
    def prop(self, p: PropSpec) -> None:
        cls = prop_class(p.class_name)
        name = f"{p.class_name}_{p.id}"
        body = self.spec.worldbody.add_body(name=name, pos=list(p.position), quat=list(yaw_to_quat(p.yaw)))
        body.add_freejoint(name=name)
        sx, sy, sz = cls.size
        rgba = list(cls.rgba)
        if "DIRTY" in p.states:
            rgba = [0.6 * c for c in rgba[:3]] + [rgba[3]]
        if cls.shape == "box":
            g = body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx, sy, sz], pos=[0, 0, sz])
        elif cls.shape == "cylinder":
            g = body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[sx, sy, 0], pos=[0, 0, sy])
        else:
            mesh_name = f"{cls.mesh}_{p.class_name}"
            if self.spec.mesh(mesh_name) is None:
                self.spec.add_mesh(
                    name=mesh_name, file=str(mesh_path(cls.mesh)), scale=[sx, sy, sz], inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
                )
            g = body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name)
        g.name = f"{name}/collision"
        g.mass, g.rgba = cls.mass, rgba
        g.friction = [1.0, 0.005, 0.0001]
        _set_collision(g, cg.PROP)
        if p.class_name == "mug":
            handle = body.add_geom(
                name=f"{name}/handle",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.008, 0.012, 0.03],
                pos=[sx + 0.008, 0, sy],
                rgba=rgba,
                mass=0.0,
            )
            _set_collision(handle, cg.VISUAL)
            handle.group = cg.VISUAL_GROUP
        props = frozenset(p.properties) if p.properties is not None else cls.properties
        self.nodes[p.id] = NodeInfo(p.id, p.class_name, "prop", cls.category, props, room_id=p.room_id)
        if "SURFACES" in props:
            top = 2 * (sy if cls.shape == "cylinder" else sz)
            half = (sx * 0.8, (sx if cls.shape == "cylinder" else sy) * 0.8, 0.0)
            self.regions.append((p.id, "top", "surface", name, np.array([0, 0, top]), np.array(half)))

    def robot(self) -> None:
        robot = mujoco.MjSpec.from_file(str(ROBOT_XML))
        frame = self.spec.worldbody.add_frame()
        self.spec.attach(robot, prefix=ROBOT_PREFIX, frame=frame)
        base = self.spec.body(f"{ROBOT_PREFIX}base")
        eye = np.array([-1.3, -1.0, 3.8])
        cam = base.add_camera(name="follow", pos=list(eye), xyaxes=look_at_xyaxes(eye, [0.5, 0.2, 0.5]), fovy=60)
        cam.mode = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
        r = self.scene.robot
        self.nodes[r.id] = NodeInfo(r.id, "character", "robot", "Characters", frozenset(), room_id=r.room_id)

    def grasp_welds(self) -> None:
        """One inactive weld per graspable body (props, door and drawer parts) to the gripper.

        Skills activate it only while both fingers touch the body (an assisted grasp); the readout
        treats an active weld as HOLDS.
        """
        targets = [f"{p.class_name}_{p.id}" for p in self.scene.props]
        targets += [body for _, _, _, body in self.articulations]
        for body in targets:
            eq = self.spec.add_equality(
                name=f"{GRASP_WELD_PREFIX}{body}",
                type=mujoco.mjtEq.mjEQ_WELD,
                objtype=mujoco.mjtObj.mjOBJ_BODY,
                name1=f"{ROBOT_PREFIX}gripper",
                name2=body,
            )
            eq.active = False
            eq.solref = [0.02, 1.0]

    # ---- compile ---------------------------------------------------------------------------
    def build(self) -> CompiledScene:
        self.options()
        self.floor_and_rooms()
        self.walls()
        for d in self.scene.doorways:
            if d.door_id is not None:
                self.door(d)
        for fx in self.scene.fixtures:
            self.fixture(fx)
        for p in self.scene.props:
            self.prop(p)
        self.robot()
        for a, b in self.excludes:
            self.spec.add_exclude(bodyname1=a, bodyname2=b)
        self.grasp_welds()
        self.spec.add_key(name="initial")
        model = self.spec.compile()
        index = self._index(model)
        self._keyframe(model, index)
        return CompiledScene(self.scene, model, index, self.physics)

    def _index(self, model: mujoco.MjModel) -> SceneIndex:
        bid = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
        regions = [RegionBinding(n, rn, kind, bid(b), c, h) for n, rn, kind, b, c, h in self.regions]
        arts: dict[int, list[ArticulationBinding]] = {}
        for node_id, _owner, art, body_name in self.articulations:
            j = model.joint(body_name)
            arts.setdefault(node_id, []).append(
                ArticulationBinding(
                    node_id,
                    art.name,
                    art.joint,
                    j.id,
                    int(j.qposadr[0]),
                    int(j.dofadr[0]),
                    bid(body_name),
                    float(art.closed),
                    float(art.open),
                    model.geom(f"{body_name}/handle").id,
                    model.site(f"{body_name}/handle").id,
                    art.handle_orientation,
                    model.site(f"{body_name}/handle_back").id if art.back_handle is not None else -1,
                    art.double_acting,
                )
            )
        switches = {}
        for node_id, owner in self.switches:
            j = model.joint(f"{owner}/switch")
            switches[node_id] = SwitchBinding(
                node_id, j.id, int(j.qposadr[0]), bid(f"{owner}/switch"), model.geom(f"{owner}/switch").id, ROCKER_ON_Q, -ROCKER_ON_Q
            )
        props = {}
        for p in self.scene.props:
            name = f"{p.class_name}_{p.id}"
            j = model.joint(name)
            props[p.id] = PropBinding(p.id, bid(name), int(j.qposadr[0]), int(j.dofadr[0]), (model.geom(f"{name}/collision").id,))
        owner: dict[int, int] = {}
        for node_id, info in self.nodes.items():
            if info.kind in ("fixture", "prop", "door"):
                prefix = f"{info.class_name}_{node_id}"
                for b in range(model.nbody):
                    n = model.body(b).name
                    if n == prefix or n.startswith(prefix + "/"):
                        owner[b] = node_id
        nodes = {}
        for node_id, info in self.nodes.items():
            body = next((b for b, n in owner.items() if n == node_id and model.body_parentid[b] == 0), None)
            nodes[node_id] = NodeInfo(info.id, info.class_name, info.kind, info.category, info.properties, body, info.room_id)
        robot = self._robot_binding(model)
        owner.update({b: self.scene.robot.id for b in robot.body_ids})
        return SceneIndex(
            nodes=nodes,
            regions=regions,
            articulations=arts,
            switches=switches,
            props=props,
            robot=robot,
            rooms={r.id: r.rect for r in self.scene.rooms},
            floor_of_room={r.id: r.floor_id for r in self.scene.rooms},
            body_owner=owner,
        )

    def _robot_binding(self, model: mujoco.MjModel) -> RobotBinding:
        n = len(ROBOT_PREFIX)
        joints = {
            model.joint(j).name[n:]: int(model.jnt_qposadr[j]) for j in range(model.njnt) if model.joint(j).name.startswith(ROBOT_PREFIX)
        }
        acts = {model.actuator(a).name[n:]: a for a in range(model.nu) if model.actuator(a).name.startswith(ROBOT_PREFIX)}
        bodies = frozenset(b for b in range(model.nbody) if model.body(b).name.startswith(ROBOT_PREFIX))
        geoms = frozenset(g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies)
        left = model.body(f"{ROBOT_PREFIX}left_finger").id
        right = model.body(f"{ROBOT_PREFIX}right_finger").id
        return RobotBinding(
            node_id=self.scene.robot.id,
            base_body_id=model.body(f"{ROBOT_PREFIX}base").id,
            joint_qpos_adr=joints,
            actuator_ids=acts,
            body_ids=bodies,
            geom_ids=geoms,
            left_finger_geom_ids=frozenset(g for g in geoms if model.geom_bodyid[g] == left),
            right_finger_geom_ids=frozenset(g for g in geoms if model.geom_bodyid[g] == right),
            grasp_site_id=model.site(f"{ROBOT_PREFIX}grasp").id,
            base_site_id=model.site(f"{ROBOT_PREFIX}base_center").id,
        )

    def _keyframe(self, model: mujoco.MjModel, index: SceneIndex) -> None:
        qpos = model.qpos0.copy()
        for name, q in self.initial_joint_q.items():
            qpos[model.jnt_qposadr[model.joint(name).id]] = q
        r = self.scene.robot
        rq = index.robot.joint_qpos_adr
        posture = {"base_x": r.x, "base_y": r.y, "base_yaw": r.yaw, "torso_lift": r.torso_lift, **STOW_POSTURE}
        for joint, q in posture.items():
            qpos[rq[joint]] = q
        model.key_qpos[0] = qpos
        ctrl = np.zeros(model.nu)
        for joint, act in index.robot.actuator_ids.items():
            ctrl[act] = qpos[rq[joint]]
        model.key_ctrl[0] = ctrl


# Arm folded up over the base: nothing sticks out past the base's front edge and nothing hangs
# lower than 1.05 m, so the robot can dock against tables and counters. Fingers half open.
STOW_POSTURE: dict[str, float] = {
    "shoulder_pan": 0.0, "shoulder_lift": -1.75, "elbow": 2.5, "forearm_roll": 0.0,
    "wrist_pitch": 0.82, "wrist_roll": 0.0, "left_finger": 0.04, "right_finger": 0.04,
}  # fmt: skip
STOW_LIFT = 0.65  # m


def _cut_doorways(start, end, axis, thickness: float, doorways: list[DoorwaySpec]):
    """Split a wall segment into the pieces left after removing the doorways that lie on it."""
    i = 0 if axis == "x" else 1
    j = 1 - i
    lo, hi = sorted((start[i], end[i]))
    lo, hi = lo - 0.5 * thickness, hi + 0.5 * thickness  # close the corners
    cuts = []
    for d in doorways:
        if d.axis == axis and abs(d.center[j] - start[j]) < 1e-6 and lo < d.center[i] < hi:
            cuts.append((d.center[i] - 0.5 * d.width, d.center[i] + 0.5 * d.width))
    pieces, cur = [], lo
    for a, b in sorted(cuts):
        pieces.append((cur, a))
        cur = b
    pieces.append((cur, hi))
    out = []
    for a, b in pieces:
        p0 = [0.0, 0.0]
        p1 = [0.0, 0.0]
        p0[i], p1[i], p0[j], p1[j] = a, b, start[j], start[j]
        out.append((tuple(p0), tuple(p1)))
    return out


def build_scene(scene: SceneSpec, physics: PhysicsConfig | None = None, validate: bool = True) -> CompiledScene:
    """Validate `scene`, build its MuJoCo model and bindings. Raises `SceneSpecError` if invalid."""
    if validate:
        validate_scene(scene)
    return _Builder(scene, physics or PhysicsConfig()).build()
