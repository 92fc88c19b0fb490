"""Pieces of the skills: IK convergence, the occupancy grid and path planner, the verbaliser."""

import copy
import math

import mink
import mujoco
import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial import ConvexHull

from embodied.physics.world import World
from embodied.scene.draft import FACING, SceneDraft
from embodied.state.readout import world_aabb
from skills.actions import Action
from skills.context import SkillContext
from skills.grasping import top_rotation
from skills.grips import edge_frame
from skills.ik import pose_error, se3
from skills.navigation import BasePose, NavConfig, escape_point, plan_path, pocket_exit, reachable_region
from skills.occupancy import OccupancyGrid
from skills.results import FailureKind, SkillFailure
from skills.verbalize import failure_sentence, success_sentence


@pytest.fixture(scope="module")
def world():
    d = SceneDraft("parts", rooms=[("kitchen", 5.0, 4.0), ("livingroom", 4.0, 4.0)], door_between=True, door_states={"OPEN"})
    d.add_fixture("kitchentable", 2.5, 2.0)
    d.add_fixture("fridge", 1.0, 0.41, FACING["+y"])
    d.place_robot(2.5, 0.9, math.pi / 2)
    return World.from_spec(d.finish())


def test_ik_error_shrinks_to_tolerance(world):
    ctx = SkillContext(world)
    target = se3([2.6, 1.75, 0.95], top_rotation(np.array([1.0, 0.0, 0.0])))
    ctx.ik.begin(ctx.controller.q(), near=target.translation())
    errors = []
    for _ in range(60):
        pos, rot = ctx.ik.solve(target, dt=0.05, iterations=2)
        errors.append(pos)
    assert errors[-1] < ctx.ik.config.position_tolerance
    assert all(b <= a + 1e-3 for a, b in zip(errors, errors[1:], strict=False))  # it never grows
    assert errors[0] > errors[-1]


def test_ik_reports_unreachable_targets(world):
    ctx = SkillContext(world)
    far = se3([4.8, 3.8, 2.3], np.eye(3))
    assert ctx.ik.plan(ctx.controller.q(), [far]) is None


def test_occupancy_grid_marks_furniture_and_inflates(world):
    grid = OccupancyGrid(world)
    assert not grid.is_free((2.5, 2.0))  # under the table
    assert grid.is_free((2.5, 1.0))  # open floor in front of it
    assert not grid.is_free((0.1, 2.0))  # against the west wall: inflated by the robot's radius
    assert grid.footprint_free(2.5, 1.0, 0.0, grid.config.base_half)


def test_path_planner_goes_through_the_doorway(world):
    grid = OccupancyGrid(world)
    path = plan_path(grid, (2.5, 1.0), (7.0, 2.0), NavConfig())
    assert np.allclose(path[0], (2.5, 1.0)) and np.allclose(path[-1], (7.0, 2.0))
    assert any(abs(p[0] - 5.0) < 0.6 and 1.4 < p[1] < 2.6 for p in path)  # via the doorway at x = 5
    for a, b in zip(path, path[1:], strict=False):
        assert grid.segment_free(a, b)


def test_path_planner_reports_a_blocked_goal():
    d = SceneDraft("shut", rooms=[("kitchen", 4.0, 4.0), ("bedroom", 4.0, 4.0)], door_between=True, door_states={"CLOSED"})
    world = World.from_spec(d.finish())
    with pytest.raises(SkillFailure) as err:
        plan_path(OccupancyGrid(world), (2.0, 2.0), (6.0, 2.0), NavConfig())
    assert err.value.kind is FailureKind.PATH_BLOCKED


def test_verbaliser_names_objects_as_the_script_did():
    names = {12: "apple", 5: "fridge"}
    a = Action("PUTIN", (12, 5), ("food_apple", "fridge"))
    assert failure_sentence(a, "{1} is closed", names) == "[PUTIN] <food_apple> (12) <fridge> (5) failed: <fridge> (5) is closed."
    b = Action("GRAB", (7,))
    text = failure_sentence(b, "the arm cannot reach {0} from any base pose near {node:4}", {7: "mug", 4: "kitchencabinet"})
    assert text == "[GRAB] <mug> (7) failed: the arm cannot reach <mug> (7) from any base pose near <kitchencabinet> (4)."
    assert success_sentence(b, {7: "mug"}) == "[GRAB] <mug> (7) succeeded."


def test_pose_error_is_a_metric():
    a = se3([0, 0, 0], np.eye(3))
    b = se3([0.3, 0.4, 0], mink.SO3.from_z_radians(0.5).as_matrix())
    pos, rot = pose_error(a, b)
    assert pos == pytest.approx(0.5) and rot == pytest.approx(0.5)


def _wall_boxes(world) -> list[tuple[np.ndarray, np.ndarray]]:
    m, d = world.model, world.data
    return [world_aabb(m, d, [g]) for g in range(m.ngeom) if (m.geom(g).name or "").startswith("wall")]


def test_occupancy_clearance_never_overstates_the_distance_to_walls(world):
    """A free cell's clearance is at most ~0.7 of a cell more than the true distance to any wall
    (every cell a box touches is occupied), so 'free' keeps the robot's radius off the walls."""
    grid = OccupancyGrid(world)
    walls = _wall_boxes(world)
    assert walls
    cells = np.argwhere(grid.clearance > 0)
    worst = 0.0
    for ij in cells[:: max(1, len(cells) // 4000)]:
        p = grid.to_world(ij)
        true = min(float(np.linalg.norm(np.clip(p, lo[:2], hi[:2]) - p)) for lo, hi in walls)
        worst = max(worst, float(grid.clearance[tuple(ij)]) - true)
    assert worst <= 0.71 * grid.config.resolution + 1e-9


def test_boxed_in_base_slides_out_to_free_floor(world):
    """Pressed against a wall (inside the inflated zone), the path starts with a straight slide at
    the current heading whose footprint stays clear, to a free cell."""
    grid = OccupancyGrid(world)
    west = max(float(hi[0]) for lo, hi in _wall_boxes(world) if hi[0] < 0.5 and lo[1] < 2.0 < hi[1])
    pose = BasePose(west + 0.28, 2.0, 0.0)  # 0.28 m from the west wall, facing away from it
    assert not grid.is_free(pose.xy) and grid.footprint_free(pose.x, pose.y, pose.yaw, grid.config.base_half)
    out = escape_point(grid, pose)
    assert out is not None and grid.is_free(out)
    direction = (out - pose.xy) / np.linalg.norm(out - pose.xy)
    for s in np.arange(0.1, float(np.linalg.norm(out - pose.xy)), 0.02):
        assert grid.footprint_free(*(pose.xy + direction * s), pose.yaw, grid.config.base_half)
    path = plan_path(grid, pose.xy, (2.5, 1.0), NavConfig(), start_yaw=pose.yaw)
    assert np.allclose(path[0], pose.xy) and np.allclose(path[1], out)


def _with_pocket(grid: OccupancyGrid, gap: float) -> OccupancyGrid:
    """`grid` with a 1.1 m square pen round (7.0, 2.0) in the living room, open by `gap` (m) in its north side."""
    out = copy.copy(grid)
    occupied = grid.occupied.copy()
    bars = [(6.4, 1.4, 6.45, 2.6), (7.55, 1.4, 7.6, 2.6), (6.4, 1.4, 7.6, 1.45)]  # west, east, south
    bars += [(6.4, 2.55, 7.0 - gap / 2, 2.6), (7.0 + gap / 2, 2.55, 7.6, 2.6)]  # north, either side of the gap
    for x0, y0, x1, y1 in bars:
        (i0, j0), (i1, j1) = grid.to_cell((x0, y0)), grid.to_cell((x1, y1))
        occupied[i0 : i1 + 1, j0 : j1 + 1] = True
    out.occupied = occupied
    out.clearance = ndimage.distance_transform_edt(~occupied) * grid.config.resolution
    out.free = out.clearance > grid.config.robot_radius
    return out


def test_the_robot_squeezes_out_of_a_pocket_but_never_into_one(world):
    """A pen whose opening (0.52 m) is narrower than the tight search allows, but wider than the
    last, pocket-leaving one: the robot inside finds a way out, a robot outside finds no way in,
    and the region it can reach says the same. Shut the pen, and there is no way out either."""
    grid = _with_pocket(OccupancyGrid(world), 0.52)
    inside, outside = np.array([7.0, 2.0]), np.array([2.5, 1.0])
    assert grid.is_free(inside) and not grid.relaxed(grid.config.tight_radius).is_free((7.0, 2.575))
    path = plan_path(grid, inside, outside, NavConfig())
    assert np.allclose(path[0], inside) and np.allclose(path[-1], outside)
    pairs = zip(path, path[1:], strict=False)
    crossings = [a[0] + (b[0] - a[0]) * (2.575 - a[1]) / (b[1] - a[1]) for a, b in pairs if (a[1] - 2.575) * (b[1] - 2.575) < 0]
    over_the_pen = [x for x in crossings if 6.4 <= x <= 7.6]
    assert over_the_pen and all(abs(x - 7.0) < 0.26 for x in over_the_pen)  # out through the gap
    with pytest.raises(SkillFailure):
        plan_path(grid, outside, inside, NavConfig())
    assert pocket_exit(grid, outside, NavConfig()) is None
    from_inside, from_outside = reachable_region(grid, inside, NavConfig()), reachable_region(grid, outside, NavConfig())
    assert from_inside[grid.to_cell(outside)] and from_inside[grid.to_cell(inside)]
    assert from_outside[grid.to_cell(outside)] and not from_outside[grid.to_cell(inside)]
    shut = _with_pocket(OccupancyGrid(world), 0.0)
    with pytest.raises(SkillFailure):
        plan_path(shut, inside, outside, NavConfig())
    assert not reachable_region(shut, inside, NavConfig())[shut.to_cell(outside)]


def test_door_edge_grip_sits_on_the_free_edge_clear_of_the_handle(world):
    """The edge grip (CLOSE where the handle faces a wall) pinches the leaf's far vertical edge,
    approaching edge-on towards the hinge, above or below the handle."""
    idx, m, d = world.scene.index, world.model, world.data
    node, arts = next((n, a) for n, a in idx.articulations.items() if a[0].kind == "hinge" and not a[0].double_acting)
    art = arts[0]
    saved = d.qpos.copy()
    try:
        d.qpos[art.qpos_adr] = art.closed_q + 0.8 * (art.open_q - art.closed_q)
        mujoco.mj_forward(m, d)
        point, rot = edge_frame(SkillContext(world), art)
        anchor, axis = d.xanchor[art.joint_id], d.xaxis[art.joint_id]
        leaf = [g for g in range(m.ngeom) if m.geom_bodyid[g] == art.body_id and "handle" not in (m.geom(g).name or "")]
        corners = np.concatenate([np.stack(world_aabb(m, d, [g])) for g in leaf])
        reach = max(float(np.linalg.norm(np.cross(c - anchor, axis))) for c in corners)
        assert float(np.linalg.norm(np.cross(point - anchor, axis))) == pytest.approx(reach - 0.025, abs=0.03)
        assert abs(rot[2, 0]) < 1e-6 and float(np.dot(rot[:2, 0], (anchor - point)[:2])) > 0  # level, towards the hinge
        handle_lo, handle_hi = world_aabb(m, d, [art.handle_geom_id])
        assert not handle_lo[2] - 0.05 < point[2] < handle_hi[2] + 0.05
    finally:
        d.qpos[:] = saved
        mujoco.mj_forward(m, d)


def test_long_objects_are_fitted_into_cabinets_as_reached_through_the_opening(world):
    """A closed-top interior is reached through its front, so spots for a top-held object are
    fitted with it turned for a reach from in front of the opening, wherever the base stands now;
    an open surface is reached from where the base stands."""
    from skills.placing import _reach_from, region_world

    ctx = SkillContext(world)
    idx = world.scene.index
    fridge = next(n for n, info in idx.nodes.items() if info.class_name == "fridge")
    m = world.model
    _, hi = world_aabb(m, world.data, [g for g in range(m.ngeom) if m.geom_bodyid[g] == idx.nodes[fridge].body_id])
    interiors = [r for r in idx.regions_of(fridge) if r.kind == "interior"]
    assert interiors
    for region in interiors:
        center, _ = region_world(ctx, region)
        at = _reach_from(ctx, region)
        assert at[1] > hi[1] + 0.2 and abs(at[0] - center[0]) < 1e-6  # in front (the fridge faces +y), on its centre line
    table = next(n for n, info in idx.nodes.items() if info.class_name == "kitchentable")
    surface = next(r for r in idx.regions_of(table) if r.kind == "surface")
    assert np.allclose(_reach_from(ctx, surface), ctx.base_pose().xy)


def test_base_strafes_where_it_cannot_turn_and_turns_early_for_a_cramped_goal():
    """Legs start with a turn to face them, except where the base has no room to turn (it then
    drives sideways); a goal heading that cannot be turned to at the goal is taken at the last
    waypoint from which the rest of the way fits at that heading."""
    from skills.navigation import time_parameterize

    cfg, dt = NavConfig(), 0.02
    pts = [np.array([0.0, 0.0]), np.array([2.0, 0.0]), np.array([2.0, -1.0])]
    free = list(time_parameterize(pts, 0.0, math.pi / 2, cfg, dt))
    assert any(abs(yaw + math.pi / 2) < 1e-6 for _, _, yaw in free)  # turned to face the second leg
    cramped = lambda xy, a, b: float(xy[0]) < 1.0  # noqa: E731  (no room to turn past x = 1)
    refs = list(time_parameterize(pts, 0.0, math.pi / 2, cfg, dt, cramped, lambda a, b, yaw: True))
    second_leg = [r for r in refs if abs(r[0] - 2.0) < 1e-9 and r[1] < -1e-6]
    assert second_leg and all(abs(yaw - math.pi / 2) < 1e-6 for _, _, yaw in second_leg)  # turned at the start, then strafed
    assert abs(refs[-1][2] - math.pi / 2) < 1e-6 and np.allclose(refs[-1][:2], pts[-1])
    stuck = list(time_parameterize(pts, 0.0, math.pi / 2, cfg, dt, cramped, lambda a, b, yaw: False))
    assert all(abs(yaw) < 1e-6 for x, _, yaw in stuck if x < 1.0)  # nowhere fits: it keeps its heading and turns at the goal


def test_base_turns_to_an_axis_of_a_leg_it_would_not_fit_along_at_its_heading():
    """A diagonal leg through a gap: strafed at the base's heading its corners would sweep into
    furniture (house 17's kitchen cabinet), and turning the short way to face the leg is blocked,
    so the base turns the other way round, to the leg's axis, and drives it backwards."""
    from skills.navigation import time_parameterize, wrap

    cfg, dt = NavConfig(), 0.02
    pts = [np.array([0.0, 0.0]), np.array([-0.5, 0.5])]
    along = 3 * math.pi / 4
    clockwise_only = lambda xy, a, b: wrap(b - a) <= 1e-9  # noqa: E731
    fits_along = lambda a, b, yaw: abs(math.sin(yaw - along)) < 1e-6  # noqa: E731
    refs = list(time_parameterize(pts, math.pi / 2, None, cfg, dt, clockwise_only, fits_along))
    moving = [r for r in refs if np.linalg.norm(r[:2]) > 1e-6]
    assert moving and all(abs(wrap(yaw + math.pi / 4)) < 1e-6 for _, _, yaw in moving)
    turns = [b - a for (_, _, a), (_, _, b) in zip(refs, refs[1:], strict=False)]
    assert all(t <= 1e-9 for t in turns)  # only clockwise
    plain = list(time_parameterize(pts, math.pi / 2, None, cfg, dt, clockwise_only, lambda a, b, yaw: True))
    assert all(abs(yaw - math.pi / 2) < 1e-6 for _, _, yaw in plain)  # where it fits, it strafes as before


def _leaf_panel(world) -> int:
    m = world.model
    return next(g for g in range(m.ngeom) if (m.geom(g).name or "").startswith("door_") and m.geom(g).name.endswith("panel"))


def test_occupancy_grid_marks_an_open_door_by_its_outline_not_its_bounding_box(world):
    """A room door open part-way stands across the world's axes: its bounding box is a third of a
    metre wide, the leaf 4 cm. The grid marks the cells the leaf touches, so the floor in the
    empty corner of that box stays usable (a box there closed the way to a cabinet between a
    door leaf and a fridge's open door), and it never marks less than the leaf."""
    m, d = world.model, world.data
    panel = _leaf_panel(world)
    grid = OccupancyGrid(world)
    lo, hi = world_aabb(m, d, [panel])
    assert min(hi[:2] - lo[:2]) > 0.2  # turned well away from the axes
    rot, half, centre = d.geom_xmat[panel].reshape(3, 3)[:2, :2], m.geom_size[panel][:2], d.geom_xpos[panel][:2]
    leaf_corners = [centre + rot @ (np.array(s) * half) for s in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
    box_corners = [lo[:2], np.array([lo[0], hi[1]]), hi[:2], np.array([hi[0], lo[1]])]
    empty = max(box_corners, key=lambda c: min(float(np.linalg.norm(c - q)) for q in leaf_corners))
    assert not grid.occupied[grid.to_cell(empty)]
    (i0, j0), (i1, j1) = grid.to_cell(lo[:2]), grid.to_cell(hi[:2])
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            local = rot.T @ (grid.to_world((i, j)) - centre)
            if np.all(np.abs(local) <= half):  # a cell whose centre lies on the leaf is marked
                assert grid.occupied[i, j], (i, j)


def test_footprints_free_agrees_with_every_cell_under_each_footprint(world):
    """The batched footprint check, with its shortcut for poses far from everything, gives the
    answer of looking up every cell under each footprint, near furniture and in open floor."""
    grid = OccupancyGrid(world)
    half = grid.config.base_half
    rng = np.random.default_rng(0)
    ext = world.scene.spec.extent()
    poses = np.column_stack([rng.uniform(ext.xmin, ext.xmax, 600), rng.uniform(ext.ymin, ext.ymax, 600), rng.uniform(-np.pi, np.pi, 600)])
    step = 0.5 * grid.config.resolution

    def cell_by_cell(x: float, y: float, yaw: float) -> bool:
        for u in np.arange(-half[0], half[0] + 1e-9, step):
            for v in np.arange(-half[1], half[1] + 1e-9, step):
                ij = grid.to_cell((x + math.cos(yaw) * u - math.sin(yaw) * v, y + math.sin(yaw) * u + math.cos(yaw) * v))
                if not grid.in_bounds(ij) or grid.occupied[ij]:
                    return False
        return True

    expected = np.array([cell_by_cell(*p) for p in poses])
    assert 0.2 < expected.mean() < 0.8  # both answers are exercised
    np.testing.assert_array_equal(grid.footprints_free(poses, half), expected)
    assert [grid.footprint_free(*p, half) for p in poses[:50]] == list(expected[:50])


def test_open_door_outline_cells_are_skimage_polygon_perimeter_cells():
    from skimage.draw import polygon_perimeter

    from skills.occupancy import _perimeter

    rng = np.random.default_rng(1)
    shape = (60, 70)
    for _ in range(300):
        pts = rng.uniform(0, 50, (6, 2)) * rng.uniform(0.05, 1.0, 2) + rng.uniform(-5, 50, 2)  # thin ones, ones off the grid
        hull = pts[ConvexHull(pts).vertices]
        expected, got = np.zeros(shape, bool), np.zeros(shape, bool)
        expected[polygon_perimeter(hull[:, 0], hull[:, 1], shape=shape)] = True
        got[_perimeter(hull, shape)] = True
        np.testing.assert_array_equal(got, expected)


def test_the_grid_is_reused_while_only_the_robot_moves_and_rebuilt_once_a_door_moves(world):
    m, d = world.model, world.data
    saved = d.qpos.copy()
    try:
        ctx = SkillContext(world)
        first = ctx.grid()
        ctx_q = ctx.controller.qadr
        d.qpos[ctx_q[0]] += 0.4  # the base drives on
        mujoco.mj_forward(m, d)
        assert ctx.grid() is first
        hinge = next(j for j in range(m.njnt) if (m.joint(j).name or "").startswith("door_"))
        d.qpos[m.jnt_qposadr[hinge]] += 0.5
        mujoco.mj_forward(m, d)
        rebuilt = ctx.grid()
        assert rebuilt is not first and (rebuilt.occupied != first.occupied).any()
    finally:
        d.qpos[:] = saved
        mujoco.mj_forward(m, d)


def test_ik_keeps_the_held_object_where_it_is_held_off_furniture_and_off_the_base(world):
    """The box that stands in for a held object sits in the gripper's frame where it was put (a
    geom compiled "at its body's frame" ignores a later offset), and IK pairs it with the furniture
    near the target and with the robot's own base (with no collision bits, mink silently dropped
    every pair of it: a plate brought out of a low shelf was driven into the base)."""
    ctx = SkillContext(world)
    ik, m = ctx.ik, world.model
    table = next(n for n in world.scene.index.nodes.values() if n.class_name == "kitchentable")
    table_geoms = {f"static/{g}" for g in range(m.ngeom) if m.geom_bodyid[g] == table.body_id and m.geom_contype[g]}
    center = np.array([0.2, 0.0, 0.0])
    ik.hold(center, np.array([0.08, 0.08, 0.05]), np.array([1.0, 0.0, 0.0, 0.0]))
    ik.begin(ctx.controller.q(), near=np.array([2.6, 1.75, 0.8]))
    im, idata = ik.model, ik.configuration.data
    held, gripper = im.geom("robot/held").id, im.body("robot/gripper").id
    expected = idata.xpos[gripper] + idata.xmat[gripper].reshape(3, 3) @ center
    np.testing.assert_allclose(idata.geom_xpos[held], expected, atol=1e-6)
    partners = {b if a == "robot/held" else a for a, b in ik.avoided_pairs() if "robot/held" in (a, b)}
    assert partners & table_geoms, "the held object is not kept off the table"
    assert "robot/base_body" in partners, "the held object is not kept off the robot's base"
    ik.release()
    ik.begin(ctx.controller.q(), near=np.array([2.6, 1.75, 0.8]))
    assert not any("robot/held" in pair for pair in ik.avoided_pairs())  # nothing held, nothing to keep off
