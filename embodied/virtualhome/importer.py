"""One VirtualHome apartment as a physical `SceneSpec`, with every node it left out and why.

`import_apartment(data_dir, number)` runs the steps in order: rooms, walls and doorways from the
floor tiles (`rooms.py`), floor furniture sized to its boxes with overlaps resolved, appliances
on their hosts (`furniture.py`), props on or in their hosts (`props.py`), and the robot where the
character stands (moved to the nearest free floor). Node ids are VirtualHome's, so a program
grounded in the graph names the same objects in the physical scene.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from shapely.geometry import Point
from shapely.ops import unary_union

from embodied.scene.catalog import fixture_class
from embodied.scene.regions import fixture_footprint, room_polygon
from embodied.scene.spec import FixtureSpec, RobotSpec, SceneSpec
from embodied.scene.validate import validate_scene
from embodied.virtualhome.furniture import fixture_class_of, floor_fixture, host_ids, mount, resolve_overlaps
from embodied.virtualhome.graph import VHGraph, load_graph, scene_name
from embodied.virtualhome.left_out import LeftOut, Reason
from embodied.virtualhome.props import place_prop, prop_class_of
from embodied.virtualhome.rooms import build_layout

STRUCTURE_CATEGORIES = ("Walls", "Ceiling", "Floor", "Floors", "Windows", "Rooms", "Doors")
ROBOT_CLEARANCE = 0.45  # m from the robot's start to any furniture or wall
CHARACTER_CLASS = "character"


@dataclass
class ImportedApartment:
    number: int
    graph: VHGraph
    scene: SceneSpec
    left_out: list[LeftOut]

    def imported_ids(self) -> set[int]:
        return set(self.scene.node_ids()) & set(self.graph.nodes)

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
        for rel, weight in (("ON", 1.0), ("INSIDE", 0.5)):
            for dst in graph.targets(node.id, rel):
                hosted[dst] += weight
    ids = iter(range(max(graph.nodes) + 1, 10**9))  # fixture pieces get ids no VirtualHome node has
    kept, overlapping, pieces = resolve_overlaps(floor_fx, dict(hosted), lambda: next(ids))
    left += overlapping
    for fx in kept:
        fx.states = _initial_states(fx, graph.nodes[fx.id].states if fx.id in graph.nodes else frozenset())
    scene = SceneSpec(scene_name(number), layout.rooms, layout.walls, layout.doorways, kept, [], RobotSpec(-1, layout.rooms[0].id, 0, 0),
                      source="virtualhome", metadata={"virtualhome_scene": number, "pieces": pieces})  # fmt: skip
    for node, cls in mounted:
        fx = mount(scene, node, cls, host_ids(graph, node, scene))
        if isinstance(fx, LeftOut):
            left.append(fx)
        else:
            fx.states = _initial_states(fx, node.states)
            scene.fixtures.append(fx)
    for node, cls in props:
        p = place_prop(scene, graph, node, cls)
        (left if isinstance(p, LeftOut) else scene.props).append(p)
    scene.robot = _robot(scene, graph)
    validate_scene(scene)
    return ImportedApartment(number, graph, scene, sorted(left, key=lambda lo: lo.node))


def _robot(scene: SceneSpec, graph: VHGraph) -> RobotSpec:
    """The robot at the free floor point nearest the character (the first room's centre if none)."""
    character = next(iter(graph.of_class(CHARACTER_CLASS)), None)
    robot_id = character.id if character is not None else max(graph.nodes) + 1
    target = Point(character.center[:2]) if character is not None else Point(scene.rooms[0].rect.center)
    best = None
    for room in scene.rooms:
        blocked = unary_union([fixture_footprint(f) for f in scene.fixtures if f.room_id == room.id and f.mounted_on is None])
        free = room_polygon(scene, room.id).buffer(-ROBOT_CLEARANCE)
        free = free.difference(blocked.buffer(ROBOT_CLEARANCE)) if not blocked.is_empty else free
        if free.is_empty:
            continue
        d = free.distance(target)
        if best is None or d < best[0]:
            best = (d, room, free)
    assert best is not None, f"{scene.name}: no free floor for the robot in any room"
    _, room, free = best
    from shapely.ops import nearest_points

    p = nearest_points(free, target)[0] if not free.contains(target) else target
    return RobotSpec(robot_id, room.id, float(p.x), float(p.y))


@cache
def cached_apartment(data_dir: str, number: int) -> ImportedApartment:
    """`import_apartment`, once per process (tasks load their scene by reference)."""
    return import_apartment(Path(data_dir), number)
