"""Which edge an imported fixture door hangs on, seen from the robot: opened as far as the OPEN
skill opens it, a door should leave the floor in front of its fixture joined to the rest of the
apartment, and cut no pocket off it.

`swings.choose_hinge_sides` hangs doors by the generator's footprint rule (the leaf off the
neighbours' floor). That rule cannot see an open leaf that closes a gap between pieces of
furniture: the robot is then walled into a pocket it cannot leave, or cannot get back to the
fixture's front from where opening the door left it. Whether a gap is closed is a matter of the
base's clearance, so the test runs on the occupancy grid the navigation plans on, built from the
compiled scene with the door open.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np
from shapely.geometry import LineString

from embodied.physics.world import World
from embodied.scene.generator import GeneratorConfig
from embodied.scene.regions import open_leaves, room_polygon
from embodied.scene.spec import SceneSpec
from embodied.virtualhome.swings import HANDLE_WALL_CLEARANCE, handles
from skills.motion import COMFORT_REACH
from skills.navigation import house_floor
from skills.occupancy import GridConfig, OccupancyGrid

FRONT_CUT_OFF_COST = 100.0  # m^2-equivalent: a fixture whose front the robot cannot get to is worse than any pocket
POCKET_AREA = 0.1  # m^2 of floor (free for the base centre) an open door may cut off the house before it is hung the other way
STROKE_END = 0.3  # m past an open leaf's free edge, along the leaf, where the base centre ends the OPEN skill's pull
STROKE_SPOT_RADIUS = 0.15  # m around that point the base may end up


@dataclass(frozen=True)
class DoorFloor:
    """What one fixture's doors, opened, do to the floor the robot drives on."""

    front_joined: bool  # floor in front of the fixture, within the arm's comfortable reach of its inside, is in the house
    pocket_area: float  # m^2 of floor, in the house as the scene starts, that the open doors cut off it
    stroke_room: float  # m, the clearance the base has where the pull that opened a leaf ends (the least over the leaves)

    @property
    def cost(self) -> float:
        return self.pocket_area + (0.0 if self.front_joined else FRONT_CUT_OFF_COST)

    @property
    def workable(self) -> bool:
        return self.front_joined and self.pocket_area <= POCKET_AREA


def door_floor(world: World, node: int, house_shut: np.ndarray, fraction: float, grid_config: GridConfig) -> DoorFloor:
    """`DoorFloor` of fixture `node` with its doors and drawers opened by `fraction` of their travel;
    `house_shut` is `house_floor` of the scene as it starts. The world is left as it was."""
    m, d, idx = world.model, world.data, world.scene.index
    qpos = d.qpos.copy()
    for art in idx.articulations.get(node, []):
        d.qpos[art.qpos_adr] = art.closed_q + fraction * (art.open_q - art.closed_q)
    mujoco.mj_forward(m, d)
    grid = OccupancyGrid(world, grid_config)
    house = house_floor(grid)
    inside = [r for r in idx.regions_of(node) if r.kind == "interior"]
    body = inside[0].body_id if inside else idx.nodes[node].body_id
    target = d.xpos[body] + d.xmat[body].reshape(3, 3) @ (inside[0].center if inside else np.zeros(3))
    front = d.xmat[idx.nodes[node].body_id].reshape(3, 3)[:2, 1]  # the fixture's front faces its local +y
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    cells = np.argwhere(house)
    offset = grid.to_world(cells) - target[:2]
    dist = np.linalg.norm(offset, axis=1)
    near = (dist >= COMFORT_REACH[0]) & (dist <= COMFORT_REACH[1]) & (offset @ front > 0.0)
    cut = house_shut & grid.relaxed(grid.config.tight_radius).free & ~house  # floor the base centre could stand on, now cut off
    fx = next(f for f in world.scene.spec.fixtures if f.id == node)
    return DoorFloor(bool(near.any()), float(cut.sum()) * grid.config.resolution**2, _stroke_room(grid, open_leaves(fx, fraction)))


def _stroke_room(grid: OccupancyGrid, leaves: list[LineString]) -> float:
    """The most clearance (m) within STROKE_SPOT_RADIUS of the spot STROKE_END past each open
    leaf's free edge, the least over the leaves (inf for a fixture with no hinged door)."""
    rooms = [np.inf]
    for leaf in leaves:
        hinge, edge = (np.asarray(c) for c in leaf.coords)
        spot = edge + STROKE_END * (edge - hinge) / np.linalg.norm(edge - hinge)
        lo, hi = grid.to_cell(spot - STROKE_SPOT_RADIUS, np.floor), grid.to_cell(spot + STROKE_SPOT_RADIUS, np.ceil)
        ij = np.stack(np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij"), -1).reshape(-1, 2)
        ij = ij[(ij >= 0).all(1) & (ij < grid.shape).all(1)]
        ij = ij[np.linalg.norm(grid.to_world(ij) - spot, axis=1) <= STROKE_SPOT_RADIUS]
        rooms.append(float(grid.clearance[ij[:, 0], ij[:, 1]].max()) if len(ij) else 0.0)
    return min(rooms)


def _handles_clear_of_walls(scene: SceneSpec, index: int) -> bool:
    fx = scene.fixtures[index]
    walls = room_polygon(scene, fx.room_id).exterior
    return all(walls.distance(h) >= HANDLE_WALL_CLEARANCE for h in handles(replace(fx, mirrored=not fx.mirrored)))


def hang_doors_clear_of_pockets(scene: SceneSpec, cfg: GeneratorConfig | None = None, grid_config: GridConfig | None = None) -> list[int]:
    """Hang the other way each floor fixture's door that, opened, cuts the fixture's front or a
    pocket of more than POCKET_AREA off the house, where the other way does less of that, leaves
    the base as much room where the pull ends, and keeps the handle off the wall (in place).
    Returns the ids of the fixtures re-hung."""
    cfg, grid_config = cfg or GeneratorConfig(), grid_config or GridConfig()
    candidates = [
        i for i, fx in enumerate(scene.fixtures) if fx.mounted_on is None and open_leaves(fx) and _handles_clear_of_walls(scene, i)
    ]
    if not candidates:
        return []
    flipped = [replace(fx, mirrored=not fx.mirrored) if i in candidates else fx for i, fx in enumerate(scene.fixtures)]
    other = replace(scene, fixtures=flipped)
    worlds = (World.from_spec(scene), World.from_spec(other))
    shut = [house_floor(OccupancyGrid(w, grid_config)) for w in worlds]
    rehung = []
    for i in candidates:
        node = scene.fixtures[i].id
        drawn = door_floor(worlds[0], node, shut[0], cfg.task_open_fraction, grid_config)
        if drawn.workable:
            continue
        mirrored = door_floor(worlds[1], node, shut[1], cfg.task_open_fraction, grid_config)
        # Where the pull ends matters too: a base left there with less room (by more than a grid cell) may be boxed in.
        cells = [round(min(f.stroke_room, 10.0) / grid_config.resolution) for f in (drawn, mirrored)]
        if mirrored.cost < drawn.cost - POCKET_AREA and cells[1] >= cells[0] - 1:
            scene.fixtures[i] = other.fixtures[i]
            rehung.append(node)
    return rehung
