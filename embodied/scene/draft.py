"""`SceneDraft`: write small hand-made scenes in a few lines (tests, examples, skill set-ups).

    draft = SceneDraft("demo", rooms=[("kitchen", 5.0, 4.0)])
    table = draft.add_fixture("kitchentable", x=2.5, y=2.0)
    cup = draft.add_prop("cup", on=table)
    scene = draft.finish()

Rooms are laid out left to right along +x with a doorway between neighbours. Prop positions are
computed from the host region, so declared relations are consistent by construction.
"""

from __future__ import annotations

import math

from embodied.scene.catalog import prop_class
from embodied.scene.regions import region_frame, region_names
from embodied.scene.spec import (
    DoorwaySpec,
    FixtureSpec,
    PropSpec,
    Rect,
    Relation,
    RobotSpec,
    RoomSpec,
    SceneSpec,
    WallSpec,
)

WALL_THICKNESS = 0.1


class SceneDraft:
    """Incrementally assembled `SceneSpec`. Ids are assigned in creation order starting at 1."""

    def __init__(self, name: str, rooms: list[tuple[str, float, float]], door_between: bool = False, door_states: set[str] | None = None):
        self._next = 2  # id 1 is the robot
        self.rooms: list[RoomSpec] = []
        self.walls: list[WallSpec] = []
        self.doorways: list[DoorwaySpec] = []
        self.fixtures: list[FixtureSpec] = []
        self.props: list[PropSpec] = []
        self.name = name
        x = 0.0
        t = WALL_THICKNESS
        depth = max(d for _, _, d in rooms)
        for i, (cls, w, d) in enumerate(rooms):
            room = RoomSpec(self._id(), cls, Rect(x + t / 2, t / 2, x + w - t / 2, d - t / 2), 0)
            room.floor_id = self._id()
            self.rooms.append(room)
            if i > 0:
                prev = self.rooms[i - 1]
                door_id = self._id() if door_between else None
                self.doorways.append(
                    DoorwaySpec((room.id, prev.id), (x, 0.5 * min(depth, d)), 1.0, "y", door_id, set(door_states or {"OPEN"}))
                )
            x += w
        self.walls = [
            WallSpec((0.0, 0.0), (x, 0.0), t),
            WallSpec((0.0, depth), (x, depth), t),
            WallSpec((0.0, 0.0), (0.0, depth), t),
            WallSpec((x, 0.0), (x, depth), t),
        ]
        acc = 0.0
        for _, w, _ in rooms[:-1]:
            acc += w
            self.walls.append(WallSpec((acc, 0.0), (acc, depth), t))
        first = self.rooms[0].rect
        self.robot = RobotSpec(1, self.rooms[0].id, first.center[0], first.center[1])

    def _id(self) -> int:
        self._next += 1
        return self._next - 1

    def room_id(self, index: int = 0) -> int:
        return self.rooms[index].id

    def add_fixture(
        self,
        class_name: str,
        x: float,
        y: float,
        yaw: float = 0.0,
        states: set[str] | None = None,
        room: int = 0,
        mounted_on: int | None = None,
        size: tuple[float, float, float] | None = None,
    ) -> int:
        """Add a fixture; `yaw` turns its front (local +y) and `room` is the room's index."""
        fx = FixtureSpec(self._id(), class_name, self.rooms[room].id, x, y, yaw, size, mounted_on, "top", set(states or ()))
        self.fixtures.append(fx)
        return fx.id

    def add_prop(
        self,
        class_name: str,
        on: int | None = None,
        inside: int | None = None,
        region: str | None = None,
        at: tuple[float, float] = (0.0, 0.0),
        yaw: float = 0.0,
        states: set[str] | None = None,
    ) -> int:
        """Add a prop ON a surface or INSIDE a container of node `on` / `inside`.

        `at` is the offset (m) from the region centre along the region's own axes.
        """
        host = on if on is not None else inside
        if host is None:
            raise ValueError("add_prop needs on=<node id> or inside=<node id>")
        relation = Relation.ON if on is not None else Relation.INSIDE
        kind = "surface" if relation == Relation.ON else "interior"
        spec = self._spec()
        names = [n for n, k in region_names(spec, host) if k == kind]
        if region is None:
            if not names:
                raise ValueError(f"node {host} has no {kind}; its regions are {region_names(spec, host)}")
            region = names[0]
        frame = region_frame(spec, host, region)
        x, y = frame.to_world(*at)
        room = spec.room_at(x, y) or self.rooms[0]
        p = PropSpec(self._id(), class_name, room.id, relation, host, region, (x, y, frame.support_z), yaw, set(states or ()))
        prop_class(class_name)  # fail early on unknown classes
        self.props.append(p)
        return p.id

    def place_robot(self, x: float, y: float, yaw: float = 0.0, torso_lift: float = 0.3) -> None:
        room = self._spec().room_at(x, y) or self.rooms[0]
        self.robot = RobotSpec(1, room.id, x, y, yaw, torso_lift)

    def _spec(self) -> SceneSpec:
        return SceneSpec(self.name, self.rooms, self.walls, self.doorways, self.fixtures, self.props, self.robot, source="manual")

    def finish(self) -> SceneSpec:
        return self._spec()


FACING = {"+y": 0.0, "-y": math.pi, "+x": -math.pi / 2, "-x": math.pi / 2}
"""Yaw that turns a fixture's front towards a world direction."""
