"""Bindings from scene nodes to compiled MuJoCo ids: what the readout and the skills look up.

Built once by the builder after compilation. Region geometry is stored in the frame of the body
that carries it (a fixture body, a drawer or door body, or a prop), so it follows that body.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from embodied.scene.geometry import JointKind
from embodied.scene.spec import Rect

NodeKind = Literal["robot", "room", "floor", "door", "fixture", "prop"]


@dataclass(frozen=True)
class NodeInfo:
    """One node of the scene graph: VirtualHome class, category, properties and physical body."""

    id: int
    class_name: str
    kind: NodeKind
    category: str
    properties: frozenset[str]
    body_id: int | None = None
    room_id: int | None = None


@dataclass(frozen=True)
class RegionBinding:
    """A support surface (`half[2] == 0`, plane at `center[2]`) or a container interior volume."""

    node_id: int
    name: str
    kind: Literal["surface", "interior"]
    body_id: int
    center: np.ndarray  # (3,) in the body frame, m
    half: np.ndarray  # (3,) half extents, m


@dataclass(frozen=True)
class ArticulationBinding:
    """A door hinge or drawer slide. The joint is closed at `closed_q` and fully open at `open_q`."""

    node_id: int
    name: str
    kind: JointKind
    joint_id: int
    qpos_adr: int
    dof_adr: int
    body_id: int
    closed_q: float
    open_q: float
    handle_geom_id: int
    handle_site_id: int
    handle_orientation: Literal["vertical", "horizontal"]
    back_handle_site_id: int = -1  # a handle on the far face (room doors), or -1
    double_acting: bool = False  # swings both ways from `closed_q`; opening either way counts

    def open_fraction(self, qpos: np.ndarray) -> float:
        """0 when shut, 1 when fully open."""
        frac = float((qpos[self.qpos_adr] - self.closed_q) / (self.open_q - self.closed_q))
        return abs(frac) if self.double_acting else frac


@dataclass(frozen=True)
class SwitchBinding:
    """A rocker switch: ON when its joint angle is positive."""

    node_id: int
    joint_id: int
    qpos_adr: int
    body_id: int
    geom_id: int
    on_q: float
    off_q: float


@dataclass(frozen=True)
class PropBinding:
    node_id: int
    body_id: int
    qpos_adr: int  # 7 entries: position (3) then quaternion (4)
    dof_adr: int  # 6 entries
    geom_ids: tuple[int, ...]  # collision geoms


@dataclass(frozen=True)
class RobotBinding:
    """Ids of the mobile manipulator's joints, actuators, geoms and sites."""

    node_id: int
    base_body_id: int
    joint_qpos_adr: dict[str, int]  # short joint name -> qpos address
    actuator_ids: dict[str, int]  # short actuator name -> actuator id
    body_ids: frozenset[int]
    geom_ids: frozenset[int]
    left_finger_geom_ids: frozenset[int]
    right_finger_geom_ids: frozenset[int]
    grasp_site_id: int
    base_site_id: int


@dataclass
class SceneIndex:
    """All bindings of one compiled scene."""

    nodes: dict[int, NodeInfo]
    regions: list[RegionBinding]
    articulations: dict[int, list[ArticulationBinding]]
    switches: dict[int, SwitchBinding]
    props: dict[int, PropBinding]
    robot: RobotBinding
    rooms: dict[int, Rect]
    floor_of_room: dict[int, int]
    body_owner: dict[int, int] = field(default_factory=dict)  # MuJoCo body id -> node id
    _solid_geoms: dict[int, list[int]] = field(default_factory=dict, repr=False, compare=False)  # node id -> geom ids, filled on use

    def regions_of(self, node_id: int) -> list[RegionBinding]:
        return [r for r in self.regions if r.node_id == node_id]

    def region(self, node_id: int, name: str) -> RegionBinding:
        for r in self.regions:
            if r.node_id == node_id and r.name == name:
                return r
        valid = [r.name for r in self.regions_of(node_id)]
        raise KeyError(f"node {node_id} has no region '{name}'; valid regions: {valid}")

    def solid_geoms(self, model, node_id: int) -> list[int]:
        """Ids (ascending) of the colliding geoms (contype != 0) of every body `node_id` owns,
        articulated parts included, in `model` (the compiled model these bindings index)."""
        if node_id not in self._solid_geoms:
            body = model.geom_bodyid
            self._solid_geoms[node_id] = [
                g for g in range(model.ngeom) if self.body_owner.get(int(body[g])) == node_id and model.geom_contype[g]
            ]
        return self._solid_geoms[node_id]

    def node_of_body(self, body_id: int) -> int | None:
        """Scene node that owns a MuJoCo body (articulated parts belong to their fixture)."""
        return self.body_owner.get(body_id)
