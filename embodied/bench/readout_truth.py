"""Ground truth for `embodied bench readout`, from contacts and exact geometry, not the readout.

- INSIDE c: rays from the prop's centre of mass along fixture c's own six axis directions hit c's
  collidable boxes in at least five of them (a shelf, a drawer or a basin is open on one side at
  most; a door or drawer closed makes six). No interior regions or margins are used.
- ON h: otherwise, the nodes whose supporting contacts (below the prop's centre of mass, the normal
  within 60 degrees of vertical) carry the prop: the one with the largest normal force, and any
  other carrying at least SUPPORT_SHARE of the total; the floor plane means ON the floor of the
  room under the prop. The readout is right when it names any of them.
- none: neither (hovering, held, or still falling).

Ambiguous physics, decided as follows: a prop bridging two supports (a mouse with one end on the
desk, the other on the computer's foot; a bottle leaning from the floor on a fallen box) is ON
either; a prop leaning on a wall or a fixture's side while standing on the floor is ON the floor
(a side contact carries nothing); a prop hanging over an edge but not falling (friction, or
frozen by sleeping) is ON that top; a prop resting only on a prop without SURFACES is ON that
prop, which the readout cannot say (VirtualHome keeps ON for SURFACES hosts), so it counts as
wrong; a tall prop standing in a basin with its centre of mass above the rim is ON the sink.

MuJoCo computes no contacts for sleeping bodies, so `wake_forward` recomputes the state with
sleeping off before the truth (and the readout, for the same kinematics) is read.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from embodied.physics.world import World
from embodied.scene.spec import Relation
from embodied.state.symbolic import SymbolicState

ENCLOSED_SIDES = 5  # of six axis directions that must hit the container
MIN_SUPPORT_NZ = 0.5  # cos(60 deg): a contact normal at least this vertical carries weight
SUPPORT_SHARE = 0.25  # of the total support force that makes a second host an equally right answer
RAY_LENGTH = 3.0  # m


@dataclass(frozen=True)
class Verdict:
    """A prop's placement: ON / INSIDE a host node, or none (host None). `also` holds other hosts
    that are equally right (a prop bridging two supports)."""

    relation: Relation | None  # ON or INSIDE; None: resting on nothing the scene names
    host: int | None = None
    also: tuple[int, ...] = ()

    def admits(self, other: Verdict) -> bool:
        """True when `other` (the readout) names this relation and this host or one of `also`."""
        return other.relation is self.relation and (other.host == self.host or other.host in self.also)


def wake_forward(world: World) -> None:
    """mj_forward with sleeping off, so that every body has its contacts and forces."""
    m = world.model
    flags = m.opt.enableflags
    m.opt.enableflags = flags & ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    try:
        mujoco.mj_forward(m, world.data)
    finally:
        m.opt.enableflags = flags


def readout_verdict(state: SymbolicState, prop: int, rooms: set[int]) -> Verdict:
    """What the readout says about `prop`: INSIDE a non-room node, else ON a node, else none."""
    inside = [t for t in state.targets(prop, Relation.INSIDE) if t not in rooms]
    if inside:
        return Verdict(Relation.INSIDE, inside[0])
    on = state.targets(prop, Relation.ON)
    return Verdict(Relation.ON, on[0]) if on else Verdict(None)


class TruthReader:
    """Truth verdicts of every prop of one world (call `wake_forward` first)."""

    def __init__(self, world: World):
        m, idx = world.model, world.scene.index
        self.world = world
        self.boxes: dict[int, np.ndarray] = {}
        for node, info in idx.nodes.items():
            if info.kind == "fixture":
                ids = [g for g in idx.solid_geoms(m, node) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
                self.boxes[node] = np.asarray(ids, dtype=int)
        self.floor_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")

    def verdicts(self) -> dict[int, Verdict]:
        d, idx = self.world.data, self.world.scene.index
        forces = self._support_forces()
        out = {}
        for prop, binding in idx.props.items():
            com = d.xipos[binding.body_id]
            container = self._enclosing(com)
            if container is not None:
                out[prop] = Verdict(Relation.INSIDE, container)
            elif forces.get(prop):
                by_force = sorted(forces[prop], key=forces[prop].get, reverse=True)
                total = sum(forces[prop].values())
                hosts = [self._floor_under(com) if h == -1 else h for h in by_force if forces[prop][h] >= SUPPORT_SHARE * total]
                out[prop] = Verdict(Relation.ON, hosts[0], tuple(hosts[1:]))
            else:
                out[prop] = Verdict(None)
        return out

    def _floor_under(self, com: np.ndarray) -> int | None:
        room = self.world.scene.spec.room_at(float(com[0]), float(com[1]))
        return room.floor_id if room is not None else None

    def _enclosing(self, com: np.ndarray) -> int | None:
        """The fixture enclosing `com` on ENCLOSED_SIDES or more sides, the most enclosing first."""
        best, best_hits = None, ENCLOSED_SIDES - 1
        d, idx = self.world.data, self.world.scene.index
        for node, boxes in self.boxes.items():
            if len(boxes) == 0:
                continue
            axes = d.xmat[idx.nodes[node].body_id].reshape(3, 3).T  # rows: the fixture's x, y, z
            hits = int(sum(self._ray_hits(com, sign * axis, boxes) for axis in axes for sign in (1.0, -1.0)))
            if hits > best_hits:
                best, best_hits = node, hits
        return best

    def _ray_hits(self, origin: np.ndarray, direction: np.ndarray, boxes: np.ndarray) -> bool:
        """True when the ray hits any of the boxes within RAY_LENGTH (slab test in each box frame)."""
        d = self.world.data
        rot = d.geom_xmat[boxes].reshape(-1, 3, 3)
        o = np.einsum("nji,nj->ni", rot, origin - d.geom_xpos[boxes])
        v = np.einsum("nji,j->ni", rot, direction)
        h = self.world.model.geom_size[boxes]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-h - o) / v, (h - o) / v
        parallel = np.abs(v) < 1e-12
        t1 = np.where(parallel, np.where(np.abs(o) <= h, -np.inf, np.inf), t1)  # outside a parallel slab: never enters
        t2 = np.where(parallel, np.inf, t2)
        near = np.minimum(t1, t2).max(axis=1)
        far = np.maximum(t1, t2).min(axis=1)
        return bool(np.any((far >= np.maximum(near, 0.0)) & (near <= RAY_LENGTH)))

    def _support_forces(self) -> dict[int, dict[int, float]]:
        """prop -> {host node (-1: the floor plane): normal force (N)} over supporting contacts."""
        m, d, idx = self.world.model, self.world.data, self.world.scene.index
        body_prop = {b.body_id: p for p, b in idx.props.items()}
        out: dict[int, dict[int, float]] = {}
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            for mine, other, sign in ((c.geom1, c.geom2, -1.0), (c.geom2, c.geom1, 1.0)):
                prop = body_prop.get(int(m.geom_bodyid[mine]))
                if prop is None:
                    continue
                normal = sign * c.frame[:3]  # MuJoCo's normal points from geom1 to geom2: this one points into the prop
                if normal[2] < MIN_SUPPORT_NZ or c.pos[2] >= d.xipos[idx.props[prop].body_id][2]:
                    continue
                host = -1 if other == self.floor_geom else idx.body_owner.get(int(m.geom_bodyid[other]))
                if host is None or host == idx.robot.node_id:
                    continue  # walls carry nothing upwards; the robot holds, it does not support
                mujoco.mj_contactForce(m, d, i, f6)
                out.setdefault(prop, {}).setdefault(host, 0.0)
                out[prop][host] += max(float(f6[0]), 1e-9)  # a touching contact counts even unloaded
        return out
