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

from embodied.physics.world import World
from embodied.scene.generator import GeneratorConfig, handle_frame
from embodied.scene.regions import open_leaves
from embodied.scene.spec import FixtureSpec, SceneSpec
from embodied.virtualhome.swings import handles_clear_of_walls, leaf_overlap
from skills.motion import COMFORT_REACH
from skills.navigation import house_floor, tight_grid
from skills.occupancy import GridConfig, OccupancyGrid
from skills.placing import region_pose

FRONT_CUT_OFF_COST = 100.0  # m^2-equivalent: a fixture whose front the robot cannot get to is worse than any pocket
POCKET_AREA = 0.1  # m^2 of floor (free for the base centre) an open door may cut off the house before it is hung the other way
REHANG_MIN_GAIN = 0.1  # m^2 (of `DoorFloor.cost`) by which the other edge must do better before a door is re-hung
LEAF_HALF_THICKNESS = (
    0.02  # m, a fixture door panel's half-thickness (0.01) and a centimetre: an open leaf grown by it touches what it runs into
)
STROKE_SPOT_RADIUS = 0.15  # m around the spot where the base ends the pull (`generator.handle_frame`, `pull_standoff`)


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


def door_floor(world: World, node: int, house_shut: np.ndarray, cfg: GeneratorConfig, grid_config: GridConfig) -> DoorFloor:
    """`DoorFloor` of fixture `node` with its doors and drawers opened by `cfg.task_open_fraction`
    of their travel; `house_shut` is `house_floor` of the world with the fixture's doors shut. The
    world is left as it was."""
    m, d, idx = world.model, world.data, world.scene.index
    qpos = d.qpos.copy()
    for art in idx.articulations.get(node, []):
        d.qpos[art.qpos_adr] = art.closed_q + cfg.task_open_fraction * (art.open_q - art.closed_q)
    mujoco.mj_forward(m, d)
    grid = OccupancyGrid(world, grid_config)
    house = house_floor(grid)
    inside = [r for r in idx.regions_of(node) if r.kind == "interior"]
    target = region_pose(d, inside[0])[0] if inside else d.xpos[idx.nodes[node].body_id]
    front = d.xmat[idx.nodes[node].body_id].reshape(3, 3)[:2, 1]  # the fixture's front faces its local +y
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    cells = np.argwhere(house)
    offset = grid.to_world(cells) - target[:2]
    dist = np.linalg.norm(offset, axis=1)
    near = (dist >= COMFORT_REACH[0]) & (dist <= COMFORT_REACH[1]) & (offset @ front > 0.0)
    cut = house_shut & tight_grid(grid).free & ~house  # floor the base centre could stand on, now cut off
    fx = next(f for f in world.scene.spec.fixtures if f.id == node)
    return DoorFloor(bool(near.any()), float(cut.sum()) * grid.config.resolution**2, _stroke_room(grid, fx, cfg))


def _stroke_room(grid: OccupancyGrid, fx: FixtureSpec, cfg: GeneratorConfig) -> float:
    """The most clearance (m) within STROKE_SPOT_RADIUS of where the base stands having pulled each
    hinged door of `fx` open (`pull_standoff` out from the leaf's outer face, by the handle, as the
    generator has it), the least over the leaves (0 for a fixture with none)."""
    rooms = []
    for leaf in open_leaves(fx, cfg.task_open_fraction):
        handle, out, _ = handle_frame(fx, leaf)
        spot = handle + cfg.pull_standoff * out
        lo, hi = grid.to_cell(spot - STROKE_SPOT_RADIUS, np.floor), grid.to_cell(spot + STROKE_SPOT_RADIUS, np.ceil)
        ij = np.stack(np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij"), -1).reshape(-1, 2)
        ij = ij[(ij >= 0).all(1) & (ij < grid.shape).all(1)]
        ij = ij[np.linalg.norm(grid.to_world(ij) - spot, axis=1) <= STROKE_SPOT_RADIUS]
        rooms.append(float(grid.clearance[ij[:, 0], ij[:, 1]].max()) if len(ij) else 0.0)
    return min(rooms, default=0.0)


def _may_rehang(scene: SceneSpec, fx: FixtureSpec, cfg: GeneratorConfig) -> bool:
    """A floor fixture with hinged doors that, hung the other way, keep their handles off the walls
    and open without running into furniture or walls (`swings`' tests; the leaves grown by their
    half-thickness only, not by the generator's working clearance)."""
    if fx.mounted_on is not None or not open_leaves(fx):
        return False
    other = replace(fx, mirrored=not fx.mirrored)
    overlap = leaf_overlap(scene, fx, other.mirrored, cfg, clearance=LEAF_HALF_THICKNESS)
    return handles_clear_of_walls(scene, other) and overlap <= cfg.hinge_clear_area


def _shut(world: World, nodes: list[int]) -> World:
    """`world` with every door and drawer of `nodes` shut (in place)."""
    for node in nodes:
        for art in world.scene.index.articulations.get(node, []):
            world.data.qpos[art.qpos_adr] = art.closed_q
    mujoco.mj_forward(world.model, world.data)
    return world


def hang_doors_clear_of_pockets(scene: SceneSpec, cfg: GeneratorConfig | None = None, grid_config: GridConfig | None = None) -> list[int]:
    """Hang the other way each floor fixture's door that, opened, cuts the fixture's front or a
    pocket of more than POCKET_AREA off the house, where the other way does so by REHANG_MIN_GAIN
    less, leaves the base as much room where the pull ends, keeps the handle off the wall and
    swings clear of the furniture (in place). Returns the ids of the fixtures re-hung."""
    cfg, grid_config = cfg or GeneratorConfig(), grid_config or GridConfig()
    candidates = [i for i, fx in enumerate(scene.fixtures) if _may_rehang(scene, fx, cfg)]
    if not candidates:
        return []
    flipped = [replace(fx, mirrored=not fx.mirrored) if i in candidates else fx for i, fx in enumerate(scene.fixtures)]
    other = replace(scene, fixtures=flipped)
    nodes = [scene.fixtures[i].id for i in candidates]
    worlds = (_shut(World.from_spec(scene), nodes), _shut(World.from_spec(other), nodes))
    shut = [house_floor(OccupancyGrid(w, grid_config)) for w in worlds]
    rehung = []
    for i, node in zip(candidates, nodes, strict=True):
        drawn = door_floor(worlds[0], node, shut[0], cfg, grid_config)
        if drawn.workable:
            continue
        mirrored = door_floor(worlds[1], node, shut[1], cfg, grid_config)
        # Where the pull ends matters too: a base left there with less room (by more than a grid cell) may be boxed in.
        cells = [round(f.stroke_room / grid_config.resolution) for f in (drawn, mirrored)]
        if mirrored.cost < drawn.cost - REHANG_MIN_GAIN and cells[1] >= cells[0] - 1:
            scene.fixtures[i] = other.fixtures[i]
            rehung.append(node)
    return rehung
