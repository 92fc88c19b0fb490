"""PUTBACK / PUTIN / PUTOBJBACK / DROP: sample a collision-free spot, lower, release, retreat,
wait for rest, and verify ON / INSIDE from physics."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from embodied.scene.bindings import RegionBinding
from embodied.scene.catalog import prop_class
from embodied.scene.spec import PLACEMENTS, Relation
from embodied.state.readout import world_aabb
from skills import packing
from skills.context import SkillContext
from skills.control import FINGER_OPEN
from skills.grasping import ceiling_of, drop_held, front_rotation, host_bounds, host_top_near, outside, support_geoms, top_rotation
from skills.ik import se3
from skills.motion import ReachRequest, back_out, fold_arm, position_for, reach, transfer
from skills.results import FailureKind, SkillFailure

PLACE_CLEARANCE = 0.02  # m between a placed object and its neighbours
MAX_SPOTS = 6  # spots tried per placement, each at least SPOT_SPACING from the others
SPOT_SPACING = 0.1  # m
SPOT_GRID = (0.03, 0.01)  # m between candidate positions: coarse, then fine
DROP_HEIGHT = 0.008  # m above the support at which the object is released
DROP_HEIGHTS = (DROP_HEIGHT, 0.05)  # release heights tried in interiors, lowest first
WRIST_ABOVE_SITE = 0.25  # m of gripper and wrist above the grasp site in a top grasp
PALM_MARGIN = 0.09  # m kept between an object and the side walls of a cabinet (the palm is 0.17 m wide)
PALM_WIDTH = 0.17  # m, across the palm
WIPE_CLEARANCE = 0.06  # m between a wiped patch and its neighbours: the palm above overhangs the object by about this
PALM_BAND = 0.05  # m above and below the grasp height that a level hand and its wrist fill
LANE_BLOCKED_PENALTY = 10.0  # spot score added where a prop stands between the spot and the opening
BASIN_RELEASE_ABOVE_RIM = 0.02  # m between an open basin's rim and the bottom of an object let go into it from a level hand
COMFORT_HEIGHT = (0.45, 1.25)  # m: support heights the arm places at most reliably (others rank last)


_CORNER_SIGNS = np.array([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])  # (4, 2) footprint corners, counter-clockwise


@dataclass(frozen=True)
class Spot:
    region: RegionBinding
    position: np.ndarray  # (3,) object bottom centre, world
    score: float
    turned: bool = False  # held from above and put down a quarter turn round: the fingers close along the reach


def region_world(ctx: SkillContext, region: RegionBinding) -> tuple[np.ndarray, np.ndarray]:
    """(centre (3,), rotation (3, 3)) of a region in the world."""
    return region_pose(ctx.world.data, region)


def region_pose(data: mujoco.MjData, region: RegionBinding) -> tuple[np.ndarray, np.ndarray]:
    """(centre (3,), rotation (3, 3)) of a region in the world, from the simulation state `data`."""
    rot = data.xmat[region.body_id].reshape(3, 3)
    return data.xpos[region.body_id] + rot @ region.center, rot


@dataclass(frozen=True)
class HeldGeometry:
    """The held object seen from the grasp site: what placement needs to know about it."""

    half_xy: tuple[float, float]  # footprint half extents in the object's own frame (m)
    height: float  # m
    bottom_in_site: np.ndarray  # (3,) bottom centre in the grasp-site frame
    rotation_in_site: np.ndarray  # (3, 3) object orientation in the grasp-site frame


def held_geometry(ctx: SkillContext) -> HeldGeometry:
    held = ctx.held
    assert held is not None
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    cls = prop_class(idx.nodes[held.node_id].class_name)
    body = idx.props[held.node_id].body_id
    body_rot = d.xmat[body].reshape(3, 3)
    bottom = d.xpos[body] + body_rot @ bottom_in_body(m, d, body, idx.props[held.node_id].geom_ids)
    site = d.site_xpos[idx.robot.grasp_site_id]
    rot = d.site_xmat[idx.robot.grasp_site_id].reshape(3, 3)
    return HeldGeometry(cls.half_xy, cls.height, rot.T @ (bottom - site), rot.T @ body_rot)


def bottom_in_body(m, d, body: int, geom_ids) -> np.ndarray:
    """Centre (3,) of the bottom face of a prop's bounding box in its own body frame, the face it
    rests on when upright, whichever way the gripper has turned it while carrying."""
    ids = np.asarray(geom_ids, dtype=int)
    body_rot = d.xmat[body].reshape(3, 3)
    rel = np.einsum("ji,njk->nik", body_rot, d.geom_xmat[ids].reshape(-1, 3, 3))  # geom rotation in body frame
    c = (d.geom_xpos[ids] - d.xpos[body]) @ body_rot + np.einsum("nij,nj->ni", rel, m.geom_aabb[ids, :3])
    h = np.einsum("nij,nj->ni", np.abs(rel), m.geom_aabb[ids, 3:])
    lo, hi = (c - h).min(axis=0), (c + h).max(axis=0)
    return np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2]])


def footprint(held: HeldGeometry, gripper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(corners (4, 2) relative to the bottom centre, world half extents (2,)) of the held object's
    footprint when the gripper has rotation `gripper`."""
    r = gripper @ held.rotation_in_site
    hx, hy = held.half_xy
    corners = _CORNER_SIGNS @ np.stack([r[:2, 0] * hx, r[:2, 1] * hy])
    return corners, np.abs(corners).max(axis=0)


def free_spots(
    ctx: SkillContext, regions: list[RegionBinding], held: HeldGeometry, gripper_at, clearance: float = PLACE_CLEARANCE
) -> list[Spot]:
    """Collision-free object positions in the regions, the most reachable first, `clearance` (m)
    clear of the neighbours all round.

    `gripper_at(region, position)` gives the gripper rotation the object would be placed with, so
    the object's real (rotated) footprint is checked. Obstacles are the other props and appliances
    mounted on surfaces (a microwave on a counter), except the node that owns the regions."""
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    holding = ctx.held.node_id if ctx.held else None
    owners = {r.node_id for r in regions}
    obstacles = [world_aabb(m, d, p.geom_ids) for pid, p in idx.props.items() if pid != holding]
    for node, info in idx.nodes.items():
        if info.kind == "fixture" and node not in owners and info.body_id is not None and d.xpos[info.body_id][2] > 0.05:
            geoms = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == info.body_id and m.geom_contype[g]]
            if geoms:
                obstacles.append(world_aabb(m, d, geoms))
    base = ctx.base_pose()
    for step in SPOT_GRID:  # a finer grid only where the coarse one finds no room (a tight cabinet)
        spots = _spots_on_grid(ctx, regions, held, gripper_at, obstacles, base.xy, step, clearance)
        if spots:
            break
    return spots


def _spots_on_grid(
    ctx: SkillContext, regions, held: HeldGeometry, gripper_at, obstacles, base_xy: np.ndarray, step: float, clearance: float
) -> list[Spot]:
    spots = []
    boxes = []  # per spot: its footprint's (lo, hi) in the region frame and the region's raster (surfaces only)
    obstacle_lo = np.array([o[0] for o in obstacles], float).reshape(-1, 3)  # (N, 3) world boxes, tested all at once
    obstacle_hi = np.array([o[1] for o in obstacles], float).reshape(-1, 3)
    for region in regions:
        center, rot = region_world(ctx, region)
        if region.kind == "interior" and held.height > 2 * region.half[2] - 0.01:
            continue
        support_z = center[2] - region.half[2] if region.kind == "interior" else center[2]
        ceiling = ceiling_of(ctx, region)
        room = None
        if _keeps_room(ctx, region, ceiling):
            standing = (obstacle_lo[:, 2] < support_z + held.height) & (obstacle_hi[:, 2] > support_z + 0.002)  # on this region
            room = packing.free_raster(region.half, *packing.local_boxes(obstacle_lo[standing], obstacle_hi[standing], center, rot))
        hx, hy = float(region.half[0]), float(region.half[1])
        side = PALM_MARGIN if ceiling is not None else 0.005  # room for the palm between side walls
        band = _lane_band(ctx, region, held, gripper_at(region, center), support_z) if ctx.held is not None else None
        for u in np.arange(-hx, hx + 1e-9, step):
            for v in np.arange(-hy, hy + 1e-9, step):
                p = center + rot[:, 0] * u + rot[:, 1] * v
                p[2] = support_z
                corners, half = footprint(held, gripper_at(region, p))
                local = (corners + p[:2] - center[:2]) @ rot[:2, :2]
                if np.any(np.abs(local[:, 0]) > hx - side) or np.any(np.abs(local[:, 1]) > hy - 0.005):
                    continue
                lo = np.array([*(p[:2] - half - clearance), p[2] + 0.002])
                hi = np.array([*(p[:2] + half + clearance), p[2] + held.height])
                if np.any(np.all(lo < obstacle_hi, axis=1) & np.all(obstacle_lo < hi, axis=1)):
                    continue
                lane_blocked = band is not None and _lane_blocked(
                    p, float(half @ np.abs(rot[:2, 1])), center, rot, region, band, obstacle_lo, obstacle_hi
                )
                # Prefer the middle of the region's width, its front half, comfortable heights, then nearness.
                score = (
                    abs(u)
                    + 1.0 * (hy - v)
                    + 2.0 * max(0.0, COMFORT_HEIGHT[0] - support_z)
                    + 2.0 * max(0.0, support_z - COMFORT_HEIGHT[1])
                    + 0.2 * float(np.linalg.norm(p[:2] - base_xy))
                    + LANE_BLOCKED_PENALTY * lane_blocked  # behind another prop: tried only when nothing else is free
                )
                spots.append(Spot(region, p, score))
                boxes.append((local.min(axis=0), local.max(axis=0), room))
    # Ranked down where they would leave a surface or a basin without room for another object: every
    # spot of a small one, the best few of a large one (which has room but would take a raster each).
    ranked = []
    for k, (spot, (lo_uv, hi_uv, room)) in enumerate(sorted(zip(spots, boxes, strict=True), key=lambda sb: sb[0].score)):
        if room is not None and (k < packing.ROOM_CANDIDATES or room.size <= packing.ROOM_ALL_CELLS):
            wanted = packing.wanted_room(ctx.world.scene.index.nodes[spot.region.node_id].class_name)
            spot = dataclasses.replace(spot, score=spot.score + packing.shortfall(room, spot.region.half, lo_uv, hi_uv, wanted))
        ranked.append(spot)
    return sorted(ranked, key=lambda s: s.score)


def _keeps_room(ctx: SkillContext, region: RegionBinding, ceiling: float | None) -> bool:
    """Whether spots in `region` (closed above at `ceiling`, or None) are ranked by the room they
    leave (`packing`): surfaces, and fixed basins open above (a sink: a plate in the middle of its
    front left a cup only the back, beyond the arm's reach). Not drawers and shelves: aside there
    is against a side wall, where the fingers meet it."""
    if region.kind == "surface":
        return True
    return ceiling is None and int(ctx.world.model.body_weldid[region.body_id]) == 0


def _lane_band(
    ctx: SkillContext, region: RegionBinding, held: HeldGeometry, gripper: np.ndarray, support_z: float
) -> tuple[float, float] | None:
    """(low, high) heights (m, world) that the hand and the held object fill while they come in
    through the front of a closed-top interior to a spot on its floor at `support_z`, or None where
    the hand comes from above. A level hand (front grasp) fills PALM_BAND either side of the grasp
    height; a hand pointing down carries the object in at the approach height below the ceiling
    (as `_place_poses` lifts it) and everything above that."""
    ceiling = ceiling_of(ctx, region)
    if ceiling is None:
        return None
    site_above_bottom = -float((gripper @ held.bottom_in_site)[2])
    if ctx.held.mode == "front":
        grip_z = support_z + site_above_bottom
        return grip_z - PALM_BAND, grip_z + PALM_BAND
    site_z = support_z + DROP_HEIGHT + site_above_bottom
    up = float(np.clip(ceiling - site_z - WRIST_ABOVE_SITE - max(0.0, site_above_bottom), 0.02, ctx.config.pregrasp_offset))
    return support_z + DROP_HEIGHT + up, math.inf


def _lane_blocked(
    p: np.ndarray, depth: float, center: np.ndarray, rot: np.ndarray, region: RegionBinding, band, obstacle_lo, obstacle_hi
) -> bool:
    """True when a prop stands in the lane from a spot `p` (3,) to the front of its interior, the
    palm's width across and within the heights `band`: the hand would push it over on its way in.
    `depth` (m) is how far the object reaches from `p` towards the front."""
    u, v = float((p - center) @ rot[:, 0]), float((p - center) @ rot[:, 1])
    corners = [
        center + rot[:, 0] * (u + du) + rot[:, 1] * w
        for du in (-0.5 * PALM_WIDTH, 0.5 * PALM_WIDTH)
        for w in (v + depth, float(region.half[1]))
    ]
    lane_lo = np.array([*np.min(corners, axis=0)[:2], band[0]])
    lane_hi = np.array([*np.max(corners, axis=0)[:2], band[1]])
    return bool(np.any(np.all(lane_lo < obstacle_hi, axis=1) & np.all(obstacle_lo < lane_hi, axis=1)))


def target_regions(ctx: SkillContext, target: int, relation: str, region_name: str | None = None) -> list[RegionBinding]:
    """The surfaces (relation ON) or interiors (INSIDE) of node `target`, or just `region_name`."""
    kind = "surface" if relation == Relation.ON else "interior"
    return [r for r in ctx.world.scene.index.regions_of(target) if r.kind == kind and (region_name is None or r.name == region_name)]


def placement_spots(
    ctx: SkillContext, regions: list[RegionBinding], held: HeldGeometry, reach_from: dict[str, np.ndarray], turned: bool = False
) -> list[Spot]:
    """Free spots for the held object, best first, held as the arm would place it reaching from
    `reach_from[region.name]` (world xy), a quarter turn round if `turned`."""
    site = ctx.world.data.site_xmat[ctx.world.scene.index.robot.grasp_site_id].reshape(3, 3)
    spots = free_spots(ctx, regions, held, lambda region, p: _gripper_rotation(ctx, region, p, site, reach_from[region.name], turned))
    return [dataclasses.replace(spot, turned=True) for spot in spots] if turned else spots


def spots_to_try(spots: list[Spot]) -> list[Spot]:
    """The spots PUTBACK / PUTIN try, in order: the best first, skipping any within SPOT_SPACING of
    one already chosen (a neighbour fails for the same reason), at most MAX_SPOTS of them."""
    chosen: list[Spot] = []
    for spot in spots:
        if len(chosen) >= MAX_SPOTS:
            break
        if all(float(np.linalg.norm(spot.position - c.position)) >= SPOT_SPACING for c in chosen):
            chosen.append(spot)
    return chosen


def place(ctx: SkillContext, target: int, relation: str, region_name: str | None = None) -> None:
    """Put the held object ON a surface or INSIDE a container of node `target`."""
    assert ctx.held is not None
    idx = ctx.world.scene.index
    regions = target_regions(ctx, target, relation, region_name)
    held = held_geometry(ctx)
    site = ctx.world.data.site_xmat[idx.robot.grasp_site_id].reshape(3, 3)
    reach_from = {region.name: _reach_from(ctx, region) for region in regions}  # once per region, not per candidate
    spots = placement_spots(ctx, regions, held, reach_from)
    if not spots and ctx.held.mode == "top" and ctx.held.tilt == 0.0:
        # Nothing fits with the object along the reach (a toothbrush in a shallow, half-full cabinet): try it across.
        spots = placement_spots(ctx, regions, held, reach_from, turned=True)
    if not spots:
        raise SkillFailure(
            FailureKind.NO_SPACE, "plan", f"there is no free space {'on' if relation == Relation.ON else 'in'} {{node:{target}}} for {{0}}"
        )
    last: SkillFailure | None = None
    stopped = 0  # approaches stopped part-way
    for spot in spots_to_try(spots):
        poses = _place_poses(ctx, spot, site, held)
        part = spot.region.body_id if ctx.world.model.body_weldid[spot.region.body_id] != 0 else None
        lo, hi = (
            host_bounds(ctx, target, [], part)
            if idx.nodes[target].kind == "fixture"
            else world_aabb(ctx.world.model, ctx.world.data, idx.props[target].geom_ids)
        )
        avoid = support_geoms(ctx, target, spot.position[2])
        near = poses["place"].translation()
        host = target if idx.nodes[target].kind == "fixture" else None
        try:
            drop = _position_to_place(
                ctx, spot, site, held, ReachRequest((), lo[:2], hi[:2], near=near, avoid=avoid, what="{1}", host=host)
            )
        except SkillFailure as failure:
            last = failure
            continue
        refit = _refit_spot(ctx, regions, held, site, spot)  # the object turns with the base: re-check its footprint
        aim_from = None
        if refit is None and ctx.held.mode == "top" and ceiling_of(ctx, spot.region) is not None:
            # Nothing fits turned across this reach (a full cabinet): keep the object turned as it was when the
            # spot was chosen, square to the opening, and let the wrist make up the rest (IK decides).
            aim_from = reach_from[spot.region.name]
        elif refit is None:
            last = SkillFailure(FailureKind.NO_SPACE, "plan", f"there is no free space {'on' if relation == Relation.ON else 'in'} "
                                f"{{node:{target}}} for {{0}}, held the way the arm can reach from there")  # fmt: skip
            continue
        else:
            spot = refit
        poses = _place_poses(ctx, spot, site, held, drop=drop, aim_from=aim_from)  # re-aim from the new base pose
        prop = ctx.held.node_id
        try:
            _move_to_place(ctx, poses, near, avoid)
        except SkillFailure as failure:  # stopped on the way (a prop in the way): back out, try the next spot
            stopped += 1
            if failure.kind is not FailureKind.UNREACHABLE or stopped >= ctx.config.approach_attempts:
                raise
            last = failure
            back_out(ctx, [poses["pre"], poses["entry"]], "transport", near=near, avoid=avoid)
            continue
        opening = min(FINGER_OPEN, ctx.world.data.qpos[idx.robot.joint_qpos_adr["left_finger"]] + 0.025)
        drop_held(ctx, settle=0.3)
        ctx.controller.command_fingers(opening)
        reach(ctx, poses["retreat"], "retreat", speed=ctx.config.fine_speed, near=near, avoid=avoid)
        reach(ctx, poses["exit"], "retreat", near=near, avoid=avoid)
        fold_arm(ctx)
        wait_for_rest(ctx, prop)
        state = ctx.state()
        if not state.has(prop, relation, target):
            where = ", ".join(f"{r} {{node:{n}}}" for r in PLACEMENTS for n in state.targets(prop, r)
                              if state.nodes[n].kind != "room") or "nowhere stable"  # fmt: skip
            raise SkillFailure(
                FailureKind.PLACEMENT_UNSTABLE, "verify", f"{{0}} did not stay {relation.lower()} {{node:{target}}} (it is {where})"
            )
        return
    assert last is not None
    raise last


def _position_to_place(ctx: SkillContext, spot: Spot, site, held: HeldGeometry, where: ReachRequest) -> float:
    """Drive to a base pose from which the arm can lower the object onto `spot` (`where`: the
    furniture and what the arm may touch; its targets are the place poses); returns the
    release height (m above the support). In an interior a little higher release is tried too:
    the floor of a low appliance can lie just beyond the arm's reach from above."""
    drops = DROP_HEIGHTS if spot.region.kind == "interior" else DROP_HEIGHTS[:1]
    if ctx.held.mode == "front" and spot.region.kind == "interior" and ceiling_of(ctx, spot.region) is None:
        # An open basin (a sink): a hand held level cannot go down inside it, so it lets go just above the rim.
        rim = 2.0 * float(spot.region.half[2])  # m from the basin's floor (the spot) up to its open top
        drops = (*drops, max(drops[-1], rim + BASIN_RELEASE_ABOVE_RIM))
    for k, drop in enumerate(drops):
        try:
            targets = lambda xy, drop=drop: _listed(_place_poses(ctx, spot, site, held, xy, drop))  # noqa: E731
            position_for(ctx, dataclasses.replace(where, targets=targets))
            return drop
        except SkillFailure as failure:
            if failure.kind is not FailureKind.UNREACHABLE or k == len(drops) - 1:
                raise
    raise AssertionError("no release height")


def _reach_from(ctx: SkillContext, region: RegionBinding, standoff: float = 0.55) -> np.ndarray:
    """(2,) where the base will reach into `region` from: in front of a closed-top interior (the
    arm can only enter through its opening, so a long object turns that way), else where it stands.
    `standoff` (m) is the distance from the region's front to the base centre."""
    if region.kind != "interior" or ceiling_of(ctx, region) is None:
        return ctx.base_pose().xy
    center, rot = region_world(ctx, region)
    return (center + rot[:, 1] * (float(region.half[1]) + standoff))[:2]


def _refit_spot(ctx: SkillContext, regions, held: HeldGeometry, site: np.ndarray, spot: Spot, radius: float = 0.06) -> Spot | None:
    """The free spot nearest `spot` (within `radius` m, same region) for the object as it would be
    turned when placed from where the base stands now, or None. Spots are chosen before the base
    moves, and a long object placed from above turns with the reach direction."""
    fresh = free_spots(ctx, [spot.region], held, lambda region, p: _gripper_rotation(ctx, region, p, site, ctx.base_pose().xy, spot.turned))
    near = [s for s in fresh if float(np.linalg.norm(s.position - spot.position)) <= radius]
    best = min(near, key=lambda s: float(np.linalg.norm(s.position - spot.position))) if near else None
    return dataclasses.replace(best, turned=spot.turned) if best is not None else None


def _move_to_place(ctx: SkillContext, poses: dict[str, mink.SE3], near: np.ndarray, avoid: frozenset[int]) -> None:
    """Carry the held object in over the spot and lower it until it is down; touching down a
    little early (on a rim or a thick base) counts as down."""
    transfer(ctx, poses["entry"], "transport", near=near, avoid=avoid)
    reach(ctx, poses["pre"], "transport", near=near, avoid=avoid)
    try:
        reach(ctx, poses["place"], "lower", speed=ctx.config.fine_speed, near=near, avoid=avoid, tolerance=0.02)
    except SkillFailure as failure:
        error = ctx.world.data.site_xpos[ctx.world.scene.index.robot.grasp_site_id] - poses["place"].translation()
        if failure.kind is not FailureKind.UNREACHABLE or np.linalg.norm(error[:2]) > 0.02 or not 0.0 <= error[2] < 0.04:
            raise


def _gripper_rotation(
    ctx: SkillContext, region: RegionBinding, position: np.ndarray, site_rot: np.ndarray, base_xy: np.ndarray, turned: bool = False
) -> np.ndarray:
    """Gripper rotation for placing at `position` from a robot at `base_xy`: top grasps close
    across the reach direction (along it if `turned`), leaning as far as when the object was
    grasped (so it is put down as upright as it was picked up); front grasps point into the region."""
    if ctx.held.mode == "top":
        reach_dir = position[:2] - base_xy
        lateral = np.array([-reach_dir[1], reach_dir[0], 0.0]) / max(float(np.linalg.norm(reach_dir)), 1e-9)
        closing = np.array([reach_dir[0], reach_dir[1], 0.0]) / max(float(np.linalg.norm(reach_dir)), 1e-9) if turned else lateral
        return top_rotation(closing if float(np.dot(closing, site_rot[:, 1])) >= 0 else -closing, ctx.held.tilt, reach_dir)
    _, rot = region_world(ctx, region)
    inward = -rot[:, 1] if region.kind == "interior" else (position[:2] - base_xy)
    return front_rotation(np.asarray(inward[:2], float))


def _place_poses(
    ctx: SkillContext,
    spot: Spot,
    site_rot: np.ndarray,
    held: HeldGeometry,
    base_xy: np.ndarray | None = None,
    drop: float = DROP_HEIGHT,
    aim_from: np.ndarray | None = None,
) -> dict[str, mink.SE3]:
    """Gripper poses that put the held object's bottom centre `drop` (m) above `spot`, for a
    robot standing at `base_xy` (default: where it stands now), with the gripper turned as for a
    reach from `aim_from` (world xy; default `base_xy`)."""
    mode = ctx.held.mode
    base_xy = ctx.base_pose().xy if base_xy is None else np.asarray(base_xy, float)
    rotation = _gripper_rotation(ctx, spot.region, spot.position, site_rot, base_xy if aim_from is None else aim_from, spot.turned)
    bottom_in_site = held.bottom_in_site
    target_bottom = spot.position + [0, 0, drop]
    place_site = target_bottom - rotation @ bottom_in_site
    up = ctx.config.pregrasp_offset
    ceiling = ceiling_of(ctx, spot.region)
    if ceiling is not None:
        need = (WRIST_ABOVE_SITE if mode == "top" else 0.06) + max(0.0, float(place_site[2] - target_bottom[2]))
        up = float(np.clip(ceiling - place_site[2] - need, 0.02, up))
    elif mode == "top":  # open above: the held object's bottom clears the host's rim and the props beside the spot
        rim = max(host_top_near(ctx, spot.region.node_id, spot.position[:2]), _tallest_prop_near(ctx, spot.position[:2]))
        up = max(up, rim - float(target_bottom[2]) + 0.03)
    pre = place_site + [0, 0, up]
    lo, hi = (
        host_bounds(ctx, spot.region.node_id, [], spot.region.body_id if ctx.world.model.body_weldid[spot.region.body_id] else None)
        if ctx.world.scene.index.nodes[spot.region.node_id].kind == "fixture"
        else (spot.position - 0.1, spot.position + 0.1)
    )
    entry = outside(pre, base_xy, lo, hi)
    retreat = place_site + [0, 0, up] if mode == "top" else place_site - rotation[:, 0] * 0.12 + [0, 0, 0.01]
    exit_ = outside(retreat, base_xy, lo, hi)
    return {k: se3(p, rotation) for k, p in {"entry": entry, "pre": pre, "place": place_site, "retreat": retreat, "exit": exit_}.items()}


def _tallest_prop_near(ctx: SkillContext, xy: np.ndarray, radius: float = 0.3) -> float:
    """Top (m) of the highest prop, other than the held one, within `radius` of `xy`; -inf if none."""
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    top = -float("inf")
    for pid, p in idx.props.items():
        if ctx.held is not None and pid == ctx.held.node_id:
            continue
        lo, hi = world_aabb(m, d, p.geom_ids)
        if float(np.linalg.norm(np.clip(xy, lo[:2], hi[:2]) - xy)) < radius:
            top = max(top, float(hi[2]))
    return top


def _listed(poses: dict[str, mink.SE3]) -> list[mink.SE3]:
    return [poses["entry"], poses["pre"], poses["place"]]


def wait_for_rest(ctx: SkillContext, prop: int, speed: float = 0.02, seconds: float = 0.3, budget: float = 2.0) -> None:
    """Step until the prop has moved slower than `speed` m/s for `seconds` (at most `budget` s)."""
    c = ctx.controller
    adr = ctx.world.scene.index.props[prop].dof_adr
    still = 0.0
    for _ in range(int(budget / c.config.control_dt)):
        c.step("settle")
        v = float(np.linalg.norm(ctx.world.data.qvel[adr : adr + 3]))
        still = still + c.config.control_dt if v < speed else 0.0
        if still >= seconds:
            return


def drop(ctx: SkillContext) -> int:
    """Hold the object out in front of the base, low, and let it fall to the floor; returns its id."""
    assert ctx.held is not None
    held = ctx.held.node_id
    base = ctx.base_pose()
    d = ctx.world.data
    rot = d.site_xmat[ctx.world.scene.index.robot.grasp_site_id].reshape(3, 3).copy()
    grid = ctx.grid()
    for turn in (0.0, 0.8, -0.8, 1.5, -1.5):  # in front of the base, else to a side, where the floor is clear
        heading = np.array([math.cos(base.yaw + turn), math.sin(base.yaw + turn)])
        spot = base.xy + heading * 0.6
        if grid.footprint_free(spot[0], spot[1], base.yaw, (0.15, 0.15)):
            out = np.array([spot[0], spot[1], 0.25])
            try:
                reach(ctx, se3(out, rot), "lower", near=out, orientation=False, tolerance=0.05, track_tolerance=0.08)
                break
            except SkillFailure as failure:
                if failure.kind is not FailureKind.UNREACHABLE:
                    raise
    drop_held(ctx, settle=0.3)
    here = d.site_xpos[ctx.world.scene.index.robot.grasp_site_id].copy()
    reach(ctx, se3(here + [0, 0, 0.15], rot), "retreat", near=here, orientation=False, tolerance=0.05, track_tolerance=0.1)
    wait_for_rest(ctx, held)
    fold_arm(ctx)
    return held


def put_back(ctx: SkillContext) -> None:
    """PUTOBJBACK: return the held object to the region it was taken from."""
    assert ctx.held is not None
    if ctx.held.source is None:
        raise SkillFailure(FailureKind.PRECONDITION, "plan", "the robot does not know where {0} came from")
    host, region = ctx.held.source
    kind = next(r.kind for r in ctx.world.scene.index.regions_of(host) if r.name == region)
    place(ctx, host, Relation.ON if kind == "surface" else Relation.INSIDE, region)


def wipe(ctx: SkillContext, target: int, strokes: int = 2, stroke: float = 0.12) -> None:
    """Lower the held object onto a surface of `target` and rub it back and forth in contact.

    The palm above the object is wider than the object: patches `WIPE_CLEARANCE` clear of the
    neighbours come first, and where the arm still cannot get down to one (by a microwave's
    handle) it backs out and tries the next (`spots_to_try`), up to `approach_attempts` of them."""
    assert ctx.held is not None
    idx = ctx.world.scene.index
    regions = [r for r in idx.regions_of(target) if r.kind == "surface"]
    held = held_geometry(ctx)
    site = ctx.world.data.site_xmat[idx.robot.grasp_site_id].reshape(3, 3)

    def gripper_at(region, p):
        return _gripper_rotation(ctx, region, p, site, _reach_from(ctx, region))

    # Patches with room for the palm first; on a crowded surface, any patch the object fits.
    spots = free_spots(ctx, regions, held, gripper_at, WIPE_CLEARANCE) or free_spots(ctx, regions, held, gripper_at)
    if not spots:
        raise SkillFailure(FailureKind.NO_SPACE, "plan", "there is no clear patch of {0} to wipe")
    tries = spots_to_try(spots)[: ctx.config.approach_attempts]
    for k, spot in enumerate(tries):
        try:
            return _wipe_at(ctx, target, spots, spot, held, site, stroke, strokes)
        except SkillFailure as failure:
            if failure.kind is not FailureKind.UNREACHABLE or k == len(tries) - 1:
                raise


def _wipe_at(
    ctx: SkillContext, target: int, spots: list[Spot], spot: Spot, held: HeldGeometry, site: np.ndarray, stroke: float, strokes: int
) -> None:
    """WIPE at `spot` (one of the free `spots`): position the base, lower the object into contact,
    rub `strokes` times up to `stroke` m either way along the region's width (as far as free spots
    run), lift it off. UNREACHABLE after backing out."""
    idx, c = ctx.world.scene.index, ctx.controller
    _, region_rot = region_world(ctx, spot.region)
    stroke = min(stroke, _free_run(ctx, spots, spot, region_rot[:, 0]))
    poses = _place_poses(ctx, spot, site, held)
    lo, hi = host_bounds(ctx, target, [])
    avoid = support_geoms(ctx, target, spot.position[2])
    near = poses["place"].translation()
    position_for(
        ctx, ReachRequest(lambda xy: _listed(_place_poses(ctx, spot, site, held, xy)), lo[:2], hi[:2], near=near, avoid=avoid, host=target)
    )
    poses = _place_poses(ctx, spot, site, held)
    held_body, touched = idx.props[ctx.held.node_id].body_id, False
    try:
        transfer(ctx, poses["entry"], "approach", near=near, avoid=avoid)
        reach(ctx, poses["pre"], "approach", near=near, avoid=avoid)
        contact = poses["place"].translation() - [0, 0, DROP_HEIGHT + 0.004]
        rot = poses["place"].rotation().as_matrix()
        for k in range(2 * strokes + 1):  # down into contact, then the strokes
            end = contact + region_rot[:, 0] * (0.0 if k == 0 else stroke if k % 2 else -stroke)
            reach(ctx, se3(end, rot), "wipe", speed=ctx.config.fine_speed, near=near, avoid=avoid, tolerance=0.02, track_tolerance=0.04)
            touched |= _touches(ctx, held_body, target)
    except SkillFailure as failure:
        if failure.kind is FailureKind.UNREACHABLE:
            back_out(ctx, [poses["pre"], poses["entry"]], "wipe", near=near, avoid=avoid)
        raise
    reach(ctx, poses["pre"], "retreat", near=near, avoid=avoid, tolerance=0.03)
    reach(ctx, poses["exit"], "retreat", near=near, avoid=avoid, tolerance=0.03)
    fold_arm(ctx)
    if not touched:
        raise SkillFailure(FailureKind.UNREACHABLE, "wipe", f"{{node:{ctx.held.node_id}}} never touched {{0}}")
    c.hold(0.1, "wipe")


def _free_run(ctx: SkillContext, spots: list[Spot], spot: Spot, axis: np.ndarray) -> float:
    """How far (m, up to 0.12) the object can slide along `axis` either way over free spots."""
    free = [s.position for s in spots if s.region is spot.region]
    run = 0.0
    for step in np.arange(0.03, 0.121, 0.03):
        if all(any(np.linalg.norm(f - (spot.position + sign * axis * step)) < 0.016 for f in free) for sign in (-1, 1)):
            run = float(step)
        else:
            break
    return max(run, 0.03)


def _touches(ctx: SkillContext, body: int, node: int) -> bool:
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    for con in d.contact[: d.ncon]:
        for mine, other in ((con.geom1, con.geom2), (con.geom2, con.geom1)):
            if int(m.geom_bodyid[mine]) == body and idx.body_owner.get(int(m.geom_bodyid[other])) == node:
                return True
    return False
