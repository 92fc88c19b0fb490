"""One VirtualHome apartment as a physical `SceneSpec`, with every node it left out and why.

`import_apartment(data_dir, number)` runs the steps in order: rooms, walls and doorways from the
floor tiles (`rooms.py`), floor furniture sized to its boxes with overlaps resolved, appliances
on their hosts (`furniture.py`), doors hung (`swings.py`), props on or in their hosts
(`props.py`), the robot where the character stands (moved to the nearest free floor), and last
the doors re-hung that, opened, would wall the robot out or in (`door_pockets.py`). Node ids
are VirtualHome's, so a program grounded in the graph names the same objects in the physical
scene.
"""

from __future__ import annotations

import copy
from collections import Counter
from dataclasses import dataclass, field
from functools import cache, cached_property
from pathlib import Path

from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from embodied.errors import UsageError
from embodied.scene.catalog import fixture_class
from embodied.scene.regions import fixture_geometry
from embodied.scene.spec import FixtureSpec, Relation, RobotSpec, SceneKind, SceneSpec, rotate_xy
from embodied.scene.validate import validate_scene
from embodied.virtualhome.door_pockets import hang_doors_clear_of_pockets
from embodied.virtualhome.furniture import fixture_class_of, floor_fixture, host_ids, mount, resolve_overlaps
from embodied.virtualhome.graph import VHGraph, load_graph, scene_name, scene_number
from embodied.virtualhome.left_out import LeftOut, Reason
from embodied.virtualhome.props import place_prop, prop_class_of, standing_floor, within_reach
from embodied.virtualhome.rooms import build_layout
from embodied.virtualhome.swings import choose_door_swings, choose_hinge_sides
from skills.occupancy import GridConfig

STRUCTURE_CATEGORIES = ("Walls", "Ceiling", "Floor", "Floors", "Windows", "Rooms", "Doors")
ROBOT_CLEARANCE = 0.45  # m from the robot's start to any furniture or wall
CHARACTER_CLASS = "character"


@dataclass
class ImportedApartment:
    number: int
    graph: VHGraph
    scene: SceneSpec
    left_out: list[LeftOut]
    doors_rehung: list[int] = field(default_factory=list)  # fixtures whose doors `door_pockets` hung on the other edge

    @cached_property
    def floor(self) -> BaseGeometry:
        """`props.standing_floor` of the scene (computed once)."""
        return standing_floor(self.scene)

    def imported_ids(self) -> set[int]:
        """The graph's nodes that are in the scene (the character's id is the robot's, not imported)."""
        return (set(self.scene.node_ids()) - {self.scene.robot.id}) & set(self.graph.nodes)

    def left_out_by_class(self) -> dict[str, dict[str, int]]:
        """class -> {reason name: count} for every node not imported."""
        out: dict[str, Counter] = {}
        for lo in self.left_out:
            out.setdefault(lo.class_name, Counter())[lo.reason.name] += 1
        return {k: dict(v) for k, v in sorted(out.items())}


def _initial_states(fx: FixtureSpec, vh_states: frozenset[str]) -> set[str]:
    """The node's own states the class can take; CLOSED / OFF where VirtualHome sets neither of a pair."""
    valid = fixture_class(fx.class_name).states
    states = {s for s in vh_states if s in valid}
    for pair, default in ((("OPEN", "CLOSED"), "CLOSED"), (("ON", "OFF"), "OFF")):
        if pair[0] in valid and not states & set(pair):
            states.add(default)
    states.discard("DIRTY")
    if "CLEAN" in valid:
        states.add("CLEAN")
    return states


def import_apartment(data_dir: Path, number: int) -> ImportedApartment:
    """Apartment `number` (1..7) of the VirtualHome data at `data_dir`, validated."""
    graph = load_graph(data_dir, number)
    layout = build_layout(graph)
    rooms = {r.id: r for r in layout.rooms}
    doors = {d.door_id for d in layout.doorways if d.door_id is not None}
    floors = {r.floor_id for r in layout.rooms}
    left: list[LeftOut] = []
    floor_fx: list[FixtureSpec] = []
    mounted, props = [], []
    for node in sorted(graph.nodes.values(), key=lambda n: n.id):
        if node.id in rooms or node.id in doors or node.id in floors:
            continue
        if node.class_name == CHARACTER_CLASS:
            left.append(LeftOut(node.id, node.class_name, Reason.CHARACTER))
        elif node.id in layout.outside_doorjambs or (node.class_name == "door" and node.category == "Doors"):
            left.append(LeftOut(node.id, node.class_name, Reason.OUTSIDE_DOOR if node.class_name == "door" else Reason.STRUCTURE))
        elif node.category in STRUCTURE_CATEGORIES:
            left.append(LeftOut(node.id, node.class_name, Reason.STRUCTURE))
        elif (cls := fixture_class_of(node)) is not None:
            room = graph.room_of(node.id)
            if room not in rooms:
                left.append(LeftOut(node.id, node.class_name, Reason.NO_ROOM))
            elif fixture_class(cls).placement == "mounted":
                mounted.append((node, cls))
            else:
                fx = floor_fixture(node, cls, room, rooms[room].rect)
                (left if isinstance(fx, LeftOut) else floor_fx).append(fx)
        elif (cls := prop_class_of(node)) is not None:
            props.append((node, cls))
        else:
            left.append(LeftOut(node.id, node.class_name, Reason.NO_CLASS))
    # Priority in overlaps: the props a fixture carries; an INSIDE edge counts half, because VirtualHome also writes one for a
    # box that merely contains another (the fruit on a coffee table is INSIDE the sectional sofa around it).
    hosted: Counter = Counter()
    for node, _ in props:
        for rel, weight in ((Relation.ON, 1.0), (Relation.INSIDE, 0.5)):
            for dst in graph.targets(node.id, rel):
                hosted[dst] += weight
    ids = iter(range(max(graph.nodes) + 1, 10**9))  # fixture pieces get ids no VirtualHome node has
    kept, overlapping, pieces = resolve_overlaps(floor_fx, dict(hosted), lambda: next(ids))
    left += overlapping
    for fx in kept:
        fx.states = _initial_states(fx, graph.nodes[fx.id].states if fx.id in graph.nodes else frozenset())
    scene = SceneSpec(scene_name(number), layout.rooms, layout.walls, layout.doorways, kept, [], RobotSpec(-1, layout.rooms[0].id, 0, 0),
                      source=SceneKind.VIRTUALHOME, metadata={"virtualhome_scene": number, "pieces": pieces})  # fmt: skip
    for node, cls in mounted:
        fx = mount(scene, node, cls, host_ids(graph, node, scene))
        if isinstance(fx, LeftOut):
            left.append(fx)
        else:
            fx.states = _initial_states(fx, node.states)
            scene.fixtures.append(fx)
    choose_hinge_sides(scene)
    choose_door_swings(scene)
    floor = standing_floor(scene)
    for fx in [f for f in scene.fixtures if not switch_in_reach(f, floor)]:
        scene.fixtures.remove(fx)
        left.append(LeftOut(fx.id, graph.nodes[fx.id].class_name, Reason.OUT_OF_REACH, "its switch is out of the arm's reach"))
    for node, cls in props:
        p = place_prop(scene, graph, node, cls, floor)
        (left if isinstance(p, LeftOut) else scene.props).append(p)
    scene.robot = _robot(scene, graph, floor)
    rehung = hang_doors_clear_of_pockets(scene)
    validate_scene(scene)
    return ImportedApartment(number, graph, scene, sorted(left, key=lambda lo: lo.node), rehung)


def switch_in_reach(fx: FixtureSpec, floor: BaseGeometry) -> bool:
    """False for an appliance on a host or a wall (a lamp, a faucet, a light switch) whose switch is
    farther than REACH_RADIUS from the standing floor; True for everything else."""
    rocker = fixture_geometry(fx).rocker
    if rocker is None or not (fx.mounted_on is not None or fixture_class(fx.class_name).wall_mounted):
        return True
    dx, dy = rotate_xy(rocker.anchor[0], rocker.anchor[1], fx.yaw)
    return within_reach(floor, fx.x + dx, fx.y + dy)


def _robot(scene: SceneSpec, graph: VHGraph, floor: BaseGeometry) -> RobotSpec:
    """The robot where the character stands, moved to the nearest point of `floor` (the standing
    floor) with ROBOT_CLEARANCE around it (the first room's centre when there is no character)."""
    character = next(iter(graph.of_class(CHARACTER_CLASS)), None)
    robot_id = character.id if character is not None else scene.next_id()
    target = Point(character.center[:2]) if character is not None else Point(scene.rooms[0].rect.center)
    roomy = floor.buffer(-(ROBOT_CLEARANCE - GridConfig().tight_radius))
    spot = roomy if not roomy.is_empty else floor
    p = target if spot.contains(target) else nearest_points(spot, target)[0]
    room = scene.room_at(p.x, p.y)
    if room is None:
        raise UsageError(f"{scene.name}: the free floor nearest the character, ({p.x:.2f}, {p.y:.2f}), is in no room")
    return RobotSpec(robot_id, room.id, float(p.x), float(p.y))


@cache
def cached_apartment(data_dir: str, number: int) -> ImportedApartment:
    """`import_apartment`, once per process (tasks load their scene by reference)."""
    return import_apartment(Path(data_dir), number)


def load_apartment_scene(name: str, data_dir: str) -> SceneSpec:
    """The imported scene of apartment `name` ('TestScene3'), a fresh copy."""
    return copy.deepcopy(cached_apartment(data_dir, scene_number(name)).scene)
