"""Randomised skill trials for `embodied bench skills`: feasible instances in generated houses and
infeasible ones with the failure kind they must produce.

A trial is data: the house seed (or a hand-built scene), joint edits that set the initial state,
a base pose to start from, setup actions that must succeed first (GRAB before PUTIN), the action
under test, the expected `FailureKind`, and the postcondition read back from physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from embodied.physics.world import World
from embodied.scene.catalog import fixture_class
from embodied.scene.draft import FACING, SceneDraft
from embodied.scene.generator import generate_house
from embodied.scene.geometry import JointKind
from embodied.scene.spec import PLACEMENTS, Relation, SceneSpec
from embodied.state.goals import GoalCondition
from embodied.tasks.dataset import goal_fits
from skills.actions import Action
from skills.grasping import TOP_GRASP_HEADROOM
from skills.locomotion import node_bounds
from skills.navigation import NavConfig, approach_poses, plan_path, staging_point
from skills.occupancy import OccupancyGrid
from skills.postconditions import FACING_TOLERANCE, POINTING_TOLERANCE, SHOVE_MIN, MotionLog, heading_error
from skills.results import SkillFailure

FEASIBLE_BUCKETS = ("navigate", "grab", "putback", "putin", "open", "close", "switchon", "switchoff",
                    "turnto", "pointat", "touch", "push", "pull", "drop", "putobjback", "wipe", "symbolic")  # fmt: skip


@dataclass(frozen=True)
class Trial:
    bucket: str
    seed: int
    action: Action
    scene: str = "house"  # or the name of a hand-built scene in HAND_BUILT
    setup: tuple[Action, ...] = ()
    base: tuple[float, float, float] | None = None
    joints: tuple[tuple[int, str, float], ...] = ()  # (node, 'articulation' | 'switch', joint value)
    expected: str = "NONE"
    check: tuple = ()
    note: str = ""
    extra: dict = field(default_factory=dict, compare=False)


# ---- scene access ------------------------------------------------------------------------------
def load_scene(trial: Trial) -> SceneSpec:
    if trial.scene == "house":
        return generate_house(trial.seed)
    return HAND_BUILT[trial.scene](np.random.default_rng(trial.seed)).spec


def prepare(world: World, trial: Trial) -> None:
    """Reset `world` and apply the trial's joint edits and base pose."""
    world.reset()
    idx, d = world.scene.index, world.data
    for node, kind, value in trial.joints:
        if kind == "articulation":
            art = idx.articulations[node][0]
            if art.kind == JointKind.SLIDE:  # a drawer pulled out carries its contents along (teleported joints do not)
                inside = [p for p in idx.props if (r := world.reader.placement_of(d, p)) is not None and r.body_id == art.body_id]
                shift = d.xaxis[art.joint_id] * (value - float(d.qpos[art.qpos_adr]))
                for p in inside:
                    d.qpos[idx.props[p].qpos_adr : idx.props[p].qpos_adr + 3] += shift
            d.qpos[art.qpos_adr] = value
        else:
            d.qpos[idx.switches[node].qpos_adr] = value
    if trial.base is not None:
        rb = idx.robot
        for j, v in zip(("base_x", "base_y", "base_yaw"), trial.base, strict=True):
            d.qpos[rb.joint_qpos_adr[j]] = v
            d.ctrl[rb.actuator_ids[j]] = v
    mujoco.mj_forward(world.model, d)
    world.step(100)  # let opened drawers carry their contents and everything settle


def check(world: World, trial: Trial, log: MotionLog | None = None) -> bool:
    """Postcondition of a feasible trial, read from physics; `log` watched the trial's action
    (needed for FACING, POINTED, TOUCHED, PUSHED and PULLED)."""
    if not trial.check:
        return True
    kind, *args = trial.check
    if kind in MOTION_CHECKS:
        if log is None:
            raise ValueError(f"check {kind} needs the MotionLog that watched the action")
        return MOTION_CHECKS[kind](world, log)
    s = world.state()
    if kind == "ROOM":
        return s.room_of(s.robot_id) == args[0]
    if kind == Relation.CLOSE:
        return s.has(s.robot_id, Relation.CLOSE, args[0])
    if kind == Relation.HOLDS:
        return args[0] in s.held()
    if kind == "NOT_HELD":
        return args[0] not in s.held()
    if kind in PLACEMENTS:
        return s.has(args[0], kind, args[1])
    if kind == "STATE":
        return args[1] in s.states_of(args[0])
    raise ValueError(f"unknown check {kind}; valid checks: ROOM, CLOSE, HOLDS, NOT_HELD, ON, INSIDE, STATE, {', '.join(MOTION_CHECKS)}")


# Checks of skills that change no predicate: what their motion did to the object, from `skills.postconditions`.
MOTION_CHECKS = {
    "FACING": lambda w, log: heading_error(w, log.node) <= FACING_TOLERANCE,
    "POINTED": lambda w, log: log.min_pointing_error <= POINTING_TOLERANCE,
    "TOUCHED": lambda w, log: log.touched,
    "PUSHED": lambda w, log: log.radial_shift() >= SHOVE_MIN,
    "PULLED": lambda w, log: log.radial_shift() <= -SHOVE_MIN,
}


# ---- helpers -------------------------------------------------------------------------------------
def _pose_near(
    world: World,
    grid: OccupancyGrid,
    node: int,
    rng: np.random.Generator,
    point: np.ndarray | None = None,
    facing: np.ndarray | None = None,
) -> tuple[float, float, float] | None:
    """A free, comfortable base pose next to `node` (optionally on the side `facing` of `point`)."""
    lo, hi = node_bounds(world_ctx(world), node)
    target = 0.5 * (lo + hi) if point is None else point
    poses = approach_poses(grid, lo[:2], hi[:2], NavConfig(), _start(world), target=target)
    room = world.scene.spec.room_at(*target[:2])
    good = [p for p in poses if 0.35 <= float(np.linalg.norm(p.xy - target[:2])) <= 0.7
            and (facing is None or float(np.dot(p.xy - target[:2], facing[:2])) > 0.15)
            and (room is None or room.rect.contains(p.x, p.y))]  # fmt: skip
    if not good:
        return None
    p = good[int(rng.integers(min(3, len(good))))]
    return (p.x, p.y, p.yaw)


class _Ctx:  # the few attributes node_bounds needs
    def __init__(self, world: World):
        self.world = world


def world_ctx(world: World) -> _Ctx:
    return _Ctx(world)


def _start(world: World):
    from skills.navigation import BasePose

    r = world.scene.spec.robot
    return BasePose(r.x, r.y, r.yaw)


def _reachable(world: World, grid: OccupancyGrid, pose) -> bool:
    from skills.navigation import BasePose

    try:
        stage = staging_point(grid, BasePose(*pose)) if pose is not None else None
        if stage is None:
            return False
        plan_path(grid, _start(world).xy, stage, NavConfig())
        return True
    except SkillFailure:
        return False


def _room_reachable(world: World, grid: OccupancyGrid, room: int) -> bool:
    """Can the robot drive from its start into `room` (closed doors block the way)?"""
    rect = world.scene.index.rooms[room]
    i0, j0 = grid.to_cell((rect.xmin, rect.ymin))
    i1, j1 = grid.to_cell((rect.xmax, rect.ymax))
    cells = np.argwhere(grid.free[i0:i1, j0:j1])
    if len(cells) == 0:
        return False
    goal = grid.to_world(cells[len(cells) // 2] + [i0, j0])
    try:
        plan_path(grid, _start(world).xy, goal, NavConfig())
        return True
    except SkillFailure:
        return False


def _accessible_props(world: World) -> list[int]:
    s = world.state()
    out = []
    for pid in world.scene.index.props:
        if any("CLOSED" in s.nodes[c].states for c in s.targets(pid, Relation.INSIDE) if s.nodes[c].kind != "room"):
            continue
        if s.targets(pid, Relation.ON) or s.targets(pid, Relation.INSIDE):
            out.append(pid)
    return out


def _open_joint(world: World, node: int, fraction: float) -> tuple[int, str, float]:
    art = world.scene.index.articulations[node][0]
    return (node, "articulation", art.closed_q + fraction * (art.open_q - art.closed_q))


def _switch_joint(world: World, node: int, on: bool) -> tuple[int, str, float]:
    sw = world.scene.index.switches[node]
    return (node, "switch", sw.on_q if on else sw.off_q)


def _grasp_needs_headroom(world: World, prop: int) -> float:
    """Free height above the prop a container must offer to take it in the grasp GRAB will use."""
    s = world.state()
    host = next((c for c in s.targets(prop, Relation.ON) + s.targets(prop, Relation.INSIDE) if s.nodes[c].kind == "fixture"), None)
    interior = host is not None and s.has(prop, Relation.INSIDE, host) and world.scene.index.nodes[host].class_name != "nightstand"
    return 0.04 if interior else TOP_GRASP_HEADROOM


def _interior_height(world: World, node: int) -> float:
    regions = [r for r in world.scene.index.regions_of(node) if r.kind == "interior"]
    return max((2 * float(r.half[2]) for r in regions), default=0.0)


def _is_open_topped(world: World, node: int) -> bool:
    return world.scene.index.nodes[node].class_name in ("sink", "nightstand")


# ---- feasible trials ---------------------------------------------------------------------------------
def feasible_trials(seed: int, count: int, rng: np.random.Generator) -> list[Trial]:
    """`count` trials per bucket (where the house allows) in the house of `seed`."""
    world = World.from_spec(generate_house(seed))
    world.settle(0.5)
    grid = OccupancyGrid(world)
    s = world.state()
    idx = world.scene.index
    spec = world.scene.spec
    fixtures = [f.id for f in spec.fixtures]
    props = _accessible_props(world)
    rooms = [r.id for r in spec.rooms]
    trials: list[Trial] = []

    def add(bucket: str, n: int, make) -> None:
        made, tries = 0, 0
        while made < n and tries < 12 * n:
            tries += 1
            t = make()
            if t is not None:
                trials.append(t)
                made += 1

    def navigate():
        if rng.random() < 0.5:
            room = int(rng.choice([r for r in rooms if r != spec.robot.room_id] or rooms))
            if not _room_reachable(world, grid, room):
                return None
            return Trial("navigate", seed, Action("WALK", (room,)), check=("ROOM", room))
        node = int(rng.choice(fixtures + props))
        if _pose_near(world, grid, node, rng) is None or not _room_reachable(world, grid, s.room_of(node)):
            return None
        return Trial("navigate", seed, Action("WALK", (node,)), check=(Relation.CLOSE, node))

    def grab():
        if not props:
            return None
        p = int(rng.choice(props))
        pose = _pose_near(world, grid, p, rng)
        if pose is None or not _reachable(world, grid, pose):
            return None
        return Trial("grab", seed, Action("GRAB", (p,)), base=pose, check=(Relation.HOLDS, p))

    def put(relation: str):
        def make():
            if not props:
                return None
            p = int(rng.choice(props))
            room = s.room_of(p)
            need = "SURFACES" if relation == Relation.ON else "CONTAINERS"
            source = set(s.targets(p, Relation.ON) + s.targets(p, Relation.INSIDE))
            hosts = [f for f in fixtures if need in idx.nodes[f].properties and f not in source and s.room_of(f) == room
                     and (relation == Relation.ON or _interior_height(world, f) >= idx_height(world, p) + 0.03)]  # fmt: skip
            if relation == Relation.INSIDE:
                headroom = _grasp_needs_headroom(world, p)
                hosts = [f for f in hosts if _is_open_topped(world, f) or _interior_height(world, f) >= idx_height(world, p) + headroom]
            hosts = [f for f in hosts if goal_fits(spec, (GoalCondition(relation, p, f),), seed)]  # feasible: it has room
            if not hosts:
                return None
            target = int(rng.choice(hosts))
            pose = _pose_near(world, grid, p, rng)
            if pose is None or not _reachable(world, grid, pose):
                return None
            joints = ()
            if "CAN_OPEN" in idx.nodes[target].properties and relation == Relation.INSIDE:
                joints = (_open_joint(world, target, 0.8),)
            verb = "PUTBACK" if relation == Relation.ON else "PUTIN"
            return Trial(verb.lower(), seed, Action(verb, (p, target)), setup=(Action("GRAB", (p,)), Action("WALK", (target,))),
                         base=pose, joints=joints, check=(relation, p, target))  # fmt: skip

        return make

    def articulation(opening: bool):
        def make():
            openable = [n for n in idx.articulations]
            if not openable:
                return None
            node = int(rng.choice(openable))
            art = idx.articulations[node][0]
            start = 0.0 if opening else 0.8
            joints = (_open_joint(world, node, start),)
            if node in idx.switches:
                joints += (_switch_joint(world, node, False),)
            saved = world.data.qpos[art.qpos_adr]
            world.data.qpos[art.qpos_adr] = joints[0][2]  # where the handle will be once the trial starts
            mujoco.mj_forward(world.model, world.data)
            handle = world.data.site_xpos[art.handle_site_id].copy()
            normal = world.data.xmat[art.body_id].reshape(3, 3)[:, 1]
            face = normal if opening or not art.double_acting else None
            pose = _pose_near(world, grid, node, rng, point=handle, facing=face)
            world.data.qpos[art.qpos_adr] = saved
            mujoco.mj_forward(world.model, world.data)
            if pose is None or not _reachable(world, grid, pose):
                return None
            verb = "OPEN" if opening else "CLOSE"
            return Trial(verb.lower(), seed, Action(verb, (node,)), base=pose, joints=joints,
                         check=("STATE", node, "OPEN" if opening else "CLOSED"))  # fmt: skip

        return make

    def switch(on: bool):
        def make():
            if not idx.switches:
                return None
            node = int(rng.choice(list(idx.switches)))
            joints = (_switch_joint(world, node, not on),)
            if node in idx.articulations:
                joints += (_open_joint(world, node, 0.0),)
            sw = idx.switches[node]
            point = world.data.xpos[sw.body_id].copy()
            normal = world.data.xmat[sw.body_id].reshape(3, 3)[:, 1]
            pose = _pose_near(world, grid, node, rng, point=point, facing=normal)
            if pose is None or not _reachable(world, grid, pose):
                return None
            verb = "SWITCHON" if on else "SWITCHOFF"
            return Trial(verb.lower(), seed, Action(verb, (node,)), base=pose, joints=joints, check=("STATE", node, "ON" if on else "OFF"))

        return make

    def simple(bucket: str, verb: str, pool, setup_grab: bool = False, check_kind: str | None = None):
        def make():
            if not pool:
                return None
            node = int(rng.choice(pool))
            pose = _pose_near(world, grid, node, rng)
            if pose is None or not _reachable(world, grid, pose):
                return None
            setup = (Action("GRAB", (node,)),) if setup_grab else ()
            chk = (check_kind, node) if check_kind else ()
            return Trial(bucket, seed, Action(verb, (node,)), base=pose, setup=setup, check=chk)

        return make

    def wipe():
        if not props:
            return None
        p = int(rng.choice(props))
        room = s.room_of(p)
        surfaces = [f for f in fixtures if "SURFACES" in idx.nodes[f].properties and s.room_of(f) == room]
        pose = _pose_near(world, grid, p, rng)
        if not surfaces or pose is None or not _reachable(world, grid, pose):
            return None
        target = int(rng.choice(surfaces))
        return Trial("wipe", seed, Action("WIPE", (target,)), base=pose, setup=(Action("GRAB", (p,)), Action("WALK", (target,))),
                     check=("STATE", target, "CLEAN"))  # fmt: skip

    def symbolic():
        options = []
        for f in fixtures:
            props_f = idx.nodes[f].properties
            if "SITTABLE" in props_f:
                options.append(("SIT", f))
            if "LIEABLE" in props_f:
                options.append(("LIE", f))
            if "LOOKABLE" in props_f:
                options.append(("WATCH", f))
        for p in props:
            if "DRINKABLE" in idx.nodes[p].properties:
                options.append(("DRINK", p))
            if "EATABLE" in idx.nodes[p].properties:
                options.append(("EAT", p))
        if not options:
            return None
        verb, node = options[int(rng.integers(len(options)))]
        pose = _pose_near(world, grid, node, rng)
        if pose is None or not _reachable(world, grid, pose):
            return None
        chk = ("STATE", spec.robot.id, "SITTING" if verb == "SIT" else "LYING") if verb in ("SIT", "LIE") else ()
        return Trial("symbolic", seed, Action(verb, (node,)), base=pose, check=chk)

    add("navigate", count, navigate)
    add("grab", count, grab)
    add("putback", count, put(Relation.ON))
    add("putin", count, put(Relation.INSIDE))
    add("open", count, articulation(True))
    add("close", count, articulation(False))
    add("switchon", count, switch(True))
    add("switchoff", count, switch(False))
    add("turnto", max(1, count // 4), simple("turnto", "TURNTO", fixtures, check_kind="FACING"))
    add("pointat", max(1, count // 4), simple("pointat", "POINTAT", fixtures + props, check_kind="POINTED"))
    shovable = [p for p in props if _room_to_shove(world, p)]
    add("touch", max(1, count // 4), simple("touch", "TOUCH", props, check_kind="TOUCHED"))
    add("push", max(1, count // 4), simple("push", "PUSH", shovable, check_kind="PUSHED"))
    add("pull", max(1, count // 4), simple("pull", "PULL", shovable, check_kind="PULLED"))
    add("drop", max(1, count // 4), simple("drop", "DROP", props, setup_grab=True, check_kind="NOT_HELD"))
    add("putobjback", max(1, count // 4), simple("putobjback", "PUTOBJBACK", props, setup_grab=True, check_kind="NOT_HELD"))
    add("wipe", max(1, count // 4), wipe)
    add("symbolic", max(1, count // 4), symbolic)
    return trials


def _room_to_shove(world: World, prop: int, room: float = 0.12) -> bool:
    """A prop ON an open surface with `room` metres of free surface around it (PUSH / PULL)."""
    from embodied.state.readout import world_aabb

    region = world.reader.placement_of(world.data, prop)
    if region is None or region.kind != "surface" or world.scene.index.nodes[region.node_id].kind != "fixture":
        return False
    d, m = world.data, world.model
    rot = d.xmat[region.body_id].reshape(3, 3)
    lo, hi = world_aabb(m, d, world.scene.index.props[prop].geom_ids)
    local = rot.T @ (0.5 * (lo + hi) - d.xpos[region.body_id]) - region.center
    half = 0.5 * np.abs(rot.T @ (hi - lo))
    if np.any(np.abs(local[:2]) + half[:2] + room > region.half[:2]):
        return False
    others = [world_aabb(m, d, b.geom_ids) for q, b in world.scene.index.props.items() if q != prop]
    grown_lo, grown_hi = lo - room, hi + room
    return not any(np.all(olo[:2] < grown_hi[:2]) and np.all(grown_lo[:2] < ohi[:2]) for olo, ohi in others)


def idx_height(world: World, prop: int) -> float:
    from embodied.scene.catalog import prop_class

    return prop_class(world.scene.index.nodes[prop].class_name).height


# ---- infeasible trials -------------------------------------------------------------------------------
def infeasible_trials(seed: int, rng: np.random.Generator) -> list[Trial]:
    """Trials in the house of `seed` that must fail with a specific kind."""
    world = World.from_spec(generate_house(seed))
    world.settle(0.3)
    grid = OccupancyGrid(world)
    s = world.state()
    idx = world.scene.index
    spec = world.scene.spec
    props = _accessible_props(world)
    out: list[Trial] = []
    containers = [f for f in idx.articulations if "CONTAINERS" in idx.nodes[f].properties]
    hinged = [f for f in containers if idx.articulations[f][0].kind == JointKind.HINGE]  # closing a drawer would leave its contents behind
    inside = [(p, c) for p in idx.props for c in s.targets(p, Relation.INSIDE) if c in hinged]
    if inside:
        p, c = inside[int(rng.integers(len(inside)))]
        pose = _pose_near(world, grid, p, rng)
        if pose:
            out.append(Trial("infeasible", seed, Action("GRAB", (p,)), base=pose, joints=(_open_joint(world, c, 0.0),),
                             expected="PRECONDITION", note="prop inside a closed container"))  # fmt: skip
    if props:
        p = int(rng.choice(props))
        far_room = next((r.id for r in spec.rooms if r.id != s.room_of(p)), None)
        if far_room is not None:
            out.append(Trial("infeasible", seed, Action("GRAB", (p,)), base=None, expected="PRECONDITION", note="not close",
                             setup=(Action("WALK", (far_room,)),)))  # fmt: skip
        pose = _pose_near(world, grid, p, rng)
        if pose:
            out.append(Trial("infeasible", seed, Action("PUTBACK", (p, p)), base=pose, expected="PRECONDITION", note="not holding"))
            others = [q for q in props if q != p and s.room_of(q) == s.room_of(p)]
            if others:
                out.append(Trial("infeasible", seed, Action("GRAB", (others[0],)), base=pose, setup=(Action("GRAB", (p,)),),
                                 expected="PRECONDITION", note="hand full"))  # fmt: skip
            if containers:
                c = int(rng.choice(containers))
                out.append(Trial("infeasible", seed, Action("PUTIN", (p, c)), base=pose, setup=(Action("GRAB", (p,)),),
                                 joints=(_open_joint(world, c, 0.0),), expected="PRECONDITION", note="container closed"))  # fmt: skip
            tables = [f.id for f in spec.fixtures if "CONTAINERS" not in idx.nodes[f.id].properties]
            if tables:
                out.append(Trial("infeasible", seed, Action("PUTIN", (p, tables[0])), base=pose, setup=(Action("GRAB", (p,)),),
                                 expected="PRECONDITION", note="not a container"))  # fmt: skip
    if containers:
        c = int(rng.choice(containers))
        out.append(Trial("infeasible", seed, Action("OPEN", (c,)), joints=(_open_joint(world, c, 0.8),), expected="PRECONDITION",
                         note="already open"))  # fmt: skip
    if idx.switches:
        n = int(rng.choice(list(idx.switches)))
        out.append(Trial("infeasible", seed, Action("SWITCHON", (n,)), joints=(_switch_joint(world, n, True),), expected="PRECONDITION",
                         note="already on"))  # fmt: skip
    blocked = _blocked_room(world)
    if blocked is not None:
        door, room = blocked
        out.append(Trial("infeasible", seed, Action("WALK", (room,)), joints=(_open_joint(world, door, 0.0),), expected="PATH_BLOCKED",
                         note="behind a closed door"))  # fmt: skip
    out.append(Trial("infeasible", seed, Action("GRAB", (99999,)), expected="INVALID_ARGUMENT", note="unknown object"))
    out.append(Trial("infeasible", seed, Action("PUTIN", (spec.fixtures[0].id,)), expected="INVALID_ARGUMENT", note="wrong arity"))
    out.append(Trial("infeasible", seed, Action("FLY", (spec.fixtures[0].id,)), expected="INVALID_ARGUMENT", note="unknown verb"))
    for name, build in HAND_BUILT.items():
        hb = build(np.random.default_rng(seed))
        out.append(Trial("infeasible", seed, hb.action, scene=name, expected=hb.expected, note=name, setup=hb.setup, base=hb.base))
    return out


def _blocked_room(world: World) -> tuple[int, int] | None:
    """A door whose closing cuts the robot's room off from another room: (door, room beyond)."""
    spec = world.scene.spec
    for d in spec.doorways:
        if d.door_id is None:
            continue
        links = [x.rooms for x in spec.doorways if x is not d]
        reached, frontier = {spec.robot.room_id}, [spec.robot.room_id]
        while frontier:
            r = frontier.pop()
            for a, b in links:
                for here, there in ((a, b), (b, a)):
                    if here == r and there not in reached:
                        reached.add(there)
                        frontier.append(there)
        beyond = [r.id for r in spec.rooms if r.id not in reached]
        if beyond:
            return d.door_id, beyond[0]
    return None


# ---- hand-built infeasible scenes ----------------------------------------------------------------------
@dataclass(frozen=True)
class HandBuilt:
    spec: SceneSpec
    action: Action
    expected: str
    setup: tuple[Action, ...] = ()
    base: tuple[float, float, float] | None = None


def corner_table(rng: np.random.Generator) -> HandBuilt:
    """A table boxed into a corner by cabinets: a prop in its far corner is out of the arm's reach."""
    d = SceneDraft("corner_table", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 0.7, 3.3, math.pi / 2)  # long side along the west wall
    d.add_fixture("kitchencabinet", 1.55, 3.65, FACING["-y"])
    d.add_fixture("kitchencabinet", 2.37, 3.65, FACING["-y"])
    prop = d.add_prop(str(rng.choice(["cup", "mug", "apple"])), on=table, at=(0.5, 0.3))
    return HandBuilt(d.finish(), Action("GRAB", (prop,)), "UNREACHABLE", base=(1.45, 3.0, math.pi))


def crowded_stand(rng: np.random.Generator) -> HandBuilt:
    """A nightstand whose top is fully covered: there is no space to put anything down."""
    d = SceneDraft("crowded_stand", rooms=[("bedroom", 4.0, 4.0)])
    stand = d.add_fixture("nightstand", 2.0, 0.27, FACING["+y"])
    table = d.add_fixture("coffeetable", 2.0, 2.4)
    for u in (-0.15, 0.0, 0.15):
        for v in (-0.11, 0.06):
            d.add_prop("cereal", on=stand, at=(u, v))
    prop = d.add_prop(str(rng.choice(["cup", "book", "apple"])), on=table, at=(0.0, -0.12))
    d.place_robot(2.0, 1.45, -math.pi / 2)
    return HandBuilt(d.finish(), Action("PUTBACK", (prop, stand)), "NO_SPACE", setup=(Action("GRAB", (prop,)), Action("WALK", (stand,))))


def obstructed_cabinet(rng: np.random.Generator) -> HandBuilt:
    """A cabinet whose door swings into a chair standing just in front of its hinge: BLOCKED
    after some 35 degrees, while the handle side stays free for the robot."""
    d = SceneDraft("obstructed_cabinet", rooms=[("bathroom", 4.0, 4.0)])
    cls = "bathroomcabinet"
    w, dep, _ = fixture_class(cls).size
    cab = d.add_fixture(cls, 2.0, 0.06 + dep / 2, FACING["+y"], states={"CLOSED"})
    hinge = (2.0 - w / 2, 0.06 + dep + 0.012)
    d.add_fixture("chair", hinge[0] - 0.025 + float(rng.uniform(-0.03, 0.03)), hinge[1] + 0.375, FACING["+y"])
    return HandBuilt(d.finish(), Action("OPEN", (cab,)), "BLOCKED", base=(2.0 + w / 2 + 0.15, 0.06 + dep + 0.55, -math.pi / 2))


HAND_BUILT = {"corner_table": corner_table, "crowded_stand": crowded_stand, "obstructed_cabinet": obstructed_cabinet}
