"""Drawing skill trials in a generated house for `embodied bench skills`: feasible ones, one
bucket of verbs after another, and infeasible ones with the failure kind they must produce.

`FeasibleDraws` holds one settled house and the seeded generator that every draw takes from, so a
seed gives the same trials; each of its makers returns a `Trial` or None where the house does not
allow one (the caller draws again, up to 12 times a trial).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from embodied.bench.skill_trials import HAND_BUILT, Trial
from embodied.physics.world import World
from embodied.scene.generator import generate_house
from embodied.scene.geometry import JointKind
from embodied.scene.spec import Relation
from embodied.state.goals import GoalCondition
from embodied.tasks.dataset import goal_fits
from skills.actions import Action
from skills.grasping import TOP_GRASP_HEADROOM
from skills.locomotion import node_bounds
from skills.navigation import NavConfig, approach_poses, plan_path, staging_point
from skills.occupancy import OccupancyGrid
from skills.results import SkillFailure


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
Maker = Callable[[], Trial | None]  # one draw of a bucket's trial; None where the house did not allow it


class FeasibleDraws:
    """A settled house of `seed` and the generator every draw takes from, with a maker per bucket."""

    def __init__(self, seed: int, rng: np.random.Generator):
        self.seed, self.rng = seed, rng
        self.world = World.from_spec(generate_house(seed))
        self.world.settle(0.5)
        self.grid = OccupancyGrid(self.world)
        self.state = self.world.state()
        self.idx = self.world.scene.index
        self.spec = self.world.scene.spec
        self.fixtures = [f.id for f in self.spec.fixtures]
        self.props = _accessible_props(self.world)
        self.rooms = [r.id for r in self.spec.rooms]

    def base_pose(self, node: int, **where) -> tuple[float, float, float] | None:
        """A base pose near `node` (drawn from the house's generator; `where`: `_pose_near`'s point and
        facing) that the robot can drive to from its start, or None."""
        pose = _pose_near(self.world, self.grid, node, self.rng, **where)
        return pose if pose is not None and _reachable(self.world, self.grid, pose) else None

    def navigate(self) -> Trial | None:
        if self.rng.random() < 0.5:
            room = int(self.rng.choice([r for r in self.rooms if r != self.spec.robot.room_id] or self.rooms))
            if not _room_reachable(self.world, self.grid, room):
                return None
            return Trial("navigate", self.seed, Action("WALK", (room,)), check=("ROOM", room))
        node = int(self.rng.choice(self.fixtures + self.props))
        if _pose_near(self.world, self.grid, node, self.rng) is None or not _room_reachable(
            self.world, self.grid, self.state.room_of(node)
        ):
            return None
        return Trial("navigate", self.seed, Action("WALK", (node,)), check=(Relation.CLOSE, node))

    def grab(self) -> Trial | None:
        if not self.props:
            return None
        p = int(self.rng.choice(self.props))
        pose = self.base_pose(p)
        if pose is None:
            return None
        return Trial("grab", self.seed, Action("GRAB", (p,)), base=pose, check=(Relation.HOLDS, p))

    def put(self, relation: Relation) -> Maker:
        def make() -> Trial | None:
            if not self.props:
                return None
            p = int(self.rng.choice(self.props))
            room = self.state.room_of(p)
            need = "SURFACES" if relation == Relation.ON else "CONTAINERS"
            source = set(self.state.targets(p, Relation.ON) + self.state.targets(p, Relation.INSIDE))
            hosts = [f for f in self.fixtures if need in self.idx.nodes[f].properties and f not in source and self.state.room_of(f) == room
                     and (relation == Relation.ON or _interior_height(self.world, f) >= idx_height(self.world, p) + 0.03)]  # fmt: skip
            if relation == Relation.INSIDE:
                headroom = _grasp_needs_headroom(self.world, p)
                hosts = [
                    f
                    for f in hosts
                    if _is_open_topped(self.world, f) or _interior_height(self.world, f) >= idx_height(self.world, p) + headroom
                ]
            hosts = [f for f in hosts if goal_fits(self.spec, (GoalCondition(relation, p, f),), self.seed)]  # feasible: it has room
            if not hosts:
                return None
            target = int(self.rng.choice(hosts))
            pose = self.base_pose(p)
            if pose is None:
                return None
            joints = ()
            if "CAN_OPEN" in self.idx.nodes[target].properties and relation == Relation.INSIDE:
                joints = (_open_joint(self.world, target, 0.8),)
            verb = "PUTBACK" if relation == Relation.ON else "PUTIN"
            return Trial(verb.lower(), self.seed, Action(verb, (p, target)), setup=(Action("GRAB", (p,)), Action("WALK", (target,))),
                         base=pose, joints=joints, check=(relation, p, target))  # fmt: skip

        return make

    def articulation(self, opening: bool) -> Maker:
        def make() -> Trial | None:
            openable = [n for n in self.idx.articulations]
            if not openable:
                return None
            node = int(self.rng.choice(openable))
            art = self.idx.articulations[node][0]
            start = 0.0 if opening else 0.8
            joints = (_open_joint(self.world, node, start),)
            if node in self.idx.switches:
                joints += (_switch_joint(self.world, node, False),)
            saved = self.world.data.qpos[art.qpos_adr]
            self.world.data.qpos[art.qpos_adr] = joints[0][2]  # where the handle will be once the trial starts
            mujoco.mj_forward(self.world.model, self.world.data)
            handle = self.world.data.site_xpos[art.handle_site_id].copy()
            normal = self.world.data.xmat[art.body_id].reshape(3, 3)[:, 1]
            face = normal if opening or not art.double_acting else None
            pose = self.base_pose(node, point=handle, facing=face)  # reachability reads the grid, not the joints
            self.world.data.qpos[art.qpos_adr] = saved
            mujoco.mj_forward(self.world.model, self.world.data)
            if pose is None:
                return None
            verb = "OPEN" if opening else "CLOSE"
            return Trial(verb.lower(), self.seed, Action(verb, (node,)), base=pose, joints=joints,
                         check=("STATE", node, "OPEN" if opening else "CLOSED"))  # fmt: skip

        return make

    def switch(self, on: bool) -> Maker:
        def make() -> Trial | None:
            if not self.idx.switches:
                return None
            node = int(self.rng.choice(list(self.idx.switches)))
            joints = (_switch_joint(self.world, node, not on),)
            if node in self.idx.articulations:
                joints += (_open_joint(self.world, node, 0.0),)
            sw = self.idx.switches[node]
            point = self.world.data.xpos[sw.body_id].copy()
            normal = self.world.data.xmat[sw.body_id].reshape(3, 3)[:, 1]
            pose = self.base_pose(node, point=point, facing=normal)
            if pose is None:
                return None
            verb = "SWITCHON" if on else "SWITCHOFF"
            return Trial(
                verb.lower(), self.seed, Action(verb, (node,)), base=pose, joints=joints, check=("STATE", node, "ON" if on else "OFF")
            )

        return make

    def simple(self, bucket: str, verb: str, pool: list[int], setup_grab: bool = False, check_kind: str | None = None) -> Maker:
        def make() -> Trial | None:
            if not pool:
                return None
            node = int(self.rng.choice(pool))
            pose = self.base_pose(node)
            if pose is None:
                return None
            setup = (Action("GRAB", (node,)),) if setup_grab else ()
            chk = (check_kind, node) if check_kind else ()
            return Trial(bucket, self.seed, Action(verb, (node,)), base=pose, setup=setup, check=chk)

        return make

    def wipe(self) -> Trial | None:
        if not self.props:
            return None
        p = int(self.rng.choice(self.props))
        room = self.state.room_of(p)
        surfaces = [f for f in self.fixtures if "SURFACES" in self.idx.nodes[f].properties and self.state.room_of(f) == room]
        pose = self.base_pose(p)
        if not surfaces or pose is None:
            return None
        target = int(self.rng.choice(surfaces))
        return Trial("wipe", self.seed, Action("WIPE", (target,)), base=pose, setup=(Action("GRAB", (p,)), Action("WALK", (target,))),
                     check=("STATE", target, "CLEAN"))  # fmt: skip

    def symbolic(self) -> Trial | None:
        options = []
        for f in self.fixtures:
            props_f = self.idx.nodes[f].properties
            if "SITTABLE" in props_f:
                options.append(("SIT", f))
            if "LIEABLE" in props_f:
                options.append(("LIE", f))
            if "LOOKABLE" in props_f:
                options.append(("WATCH", f))
        for p in self.props:
            if "DRINKABLE" in self.idx.nodes[p].properties:
                options.append(("DRINK", p))
            if "EATABLE" in self.idx.nodes[p].properties:
                options.append(("EAT", p))
        if not options:
            return None
        verb, node = options[int(self.rng.integers(len(options)))]
        pose = self.base_pose(node)
        if pose is None:
            return None
        chk = ("STATE", self.spec.robot.id, "SITTING" if verb == "SIT" else "LYING") if verb in ("SIT", "LIE") else ()
        return Trial("symbolic", self.seed, Action(verb, (node,)), base=pose, check=chk)


def feasible_trials(seed: int, count: int, rng: np.random.Generator) -> list[Trial]:
    """`count` trials per bucket (where the house allows) in the house of `seed`."""
    draws = FeasibleDraws(seed, rng)
    trials: list[Trial] = []

    def add(bucket: str, n: int, make: Maker) -> None:
        made, tries = 0, 0
        while made < n and tries < 12 * n:
            tries += 1
            t = make()
            if t is not None:
                trials.append(t)
                made += 1

    add("navigate", count, draws.navigate)
    add("grab", count, draws.grab)
    add("putback", count, draws.put(Relation.ON))
    add("putin", count, draws.put(Relation.INSIDE))
    add("open", count, draws.articulation(True))
    add("close", count, draws.articulation(False))
    add("switchon", count, draws.switch(True))
    add("switchoff", count, draws.switch(False))
    add("turnto", max(1, count // 4), draws.simple("turnto", "TURNTO", draws.fixtures, check_kind="FACING"))
    add("pointat", max(1, count // 4), draws.simple("pointat", "POINTAT", draws.fixtures + draws.props, check_kind="POINTED"))
    shovable = [p for p in draws.props if _room_to_shove(draws.world, p)]
    add("touch", max(1, count // 4), draws.simple("touch", "TOUCH", draws.props, check_kind="TOUCHED"))
    add("push", max(1, count // 4), draws.simple("push", "PUSH", shovable, check_kind="PUSHED"))
    add("pull", max(1, count // 4), draws.simple("pull", "PULL", shovable, check_kind="PULLED"))
    add("drop", max(1, count // 4), draws.simple("drop", "DROP", draws.props, setup_grab=True, check_kind="NOT_HELD"))
    add("putobjback", max(1, count // 4), draws.simple("putobjback", "PUTOBJBACK", draws.props, setup_grab=True, check_kind="NOT_HELD"))
    add("wipe", max(1, count // 4), draws.wipe)
    add("symbolic", max(1, count // 4), draws.symbolic)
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
