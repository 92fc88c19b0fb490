"""Skills: each registered verb succeeds on a canonical set-up, and fails with the right kind on
infeasible ones. Parameterised over the registry, so a new skill must come with a canonical case."""

import math

import mujoco
import numpy as np
import pytest

from embodied.bench.skill_trials import HAND_BUILT
from embodied.physics.world import World
from embodied.scene.draft import FACING, SceneDraft
from embodied.state.symbolic import neighbourhood
from skills.actions import Action
from skills.context import SkillConfig
from skills.executor import SkillExecutor
from skills.grasping import TILTED_GRASP, plan_grasp
from skills.postconditions import MotionLog
from skills.registry import SKILLS
from skills.results import FailureKind
from tests.support.kitchen import CANONICAL, IDS, ROBOT, SPEC, Watch, has_state

pytestmark = pytest.mark.slow  # physics throughout: the quick tier (-m 'not slow') leaves it out


def _run(actions, config=None):
    world = World.from_spec(SPEC)
    ex = SkillExecutor(world, config)
    return world, [ex.execute(a) for a in actions]


def _run_watched(actions, config=None):
    """Run `actions`; the last one is watched by a `MotionLog` on its last argument, if it has one."""
    world = World.from_spec(SPEC)
    ex = SkillExecutor(world, config)
    results = [ex.execute(a) for a in actions[:-1]]
    last = actions[-1]
    log = Watch(world, MotionLog(world, last.args[-1]) if last.args else None)
    if log.motion is not None:
        ex.frame_hooks.append(log.motion)
    results.append(ex.execute(last))
    return world, results, log


def test_every_registered_verb_has_a_canonical_case():
    assert set(CANONICAL) == set(SKILLS)


@pytest.mark.parametrize("verb", sorted(v for v, case in CANONICAL.items() if case is not None))
def test_skill_succeeds_on_its_canonical_setup(verb):
    setup, action, check = CANONICAL[verb]
    world, results, watch = _run_watched([*setup, action])
    for r in results[:-1]:
        assert r.success, r.message
    result = results[-1]
    assert result.success, result.message
    assert result.kind is FailureKind.NONE and result.message.endswith("succeeded.")
    assert result.symbolic == SKILLS[verb].symbolic
    assert check(world, watch)
    if not result.symbolic and verb not in ("TURNTO", "LOOKAT"):
        assert result.sim_steps > 0 and result.sim_seconds > 0


@pytest.mark.parametrize(
    "actions,kind,words",
    [
        ([Action("GRAB", (IDS["milk"],))], FailureKind.PRECONDITION, "which is closed"),
        ([Action("GRAB", (IDS["cup"],)), Action("GRAB", (IDS["apple"],))], FailureKind.PRECONDITION, "hand is full"),
        ([Action("PUTBACK", (IDS["cup"], IDS["table"]))], FailureKind.PRECONDITION, "not holding"),
        ([Action("GRAB", (IDS["towel"],))], FailureKind.PRECONDITION, "not close"),
        ([Action("GRAB", (IDS["cup"],)), Action("PUTIN", (IDS["cup"], IDS["fridge"]))], FailureKind.PRECONDITION, "is closed"),
        ([Action("GRAB", (IDS["cup"],)), Action("PUTIN", (IDS["cup"], IDS["table"]))], FailureKind.PRECONDITION, "not a container"),
        ([Action("OPEN", (IDS["cabinet"],))], FailureKind.PRECONDITION, "already open"),
        ([Action("SWITCHOFF", (IDS["tv"],))], FailureKind.PRECONDITION, "already off"),
        ([Action("SWITCHON", (IDS["table"],))], FailureKind.PRECONDITION, "has no switch"),
        ([Action("FLY", (IDS["cup"],))], FailureKind.INVALID_ARGUMENT, "valid actions"),
        ([Action("GRAB", (4242,))], FailureKind.INVALID_ARGUMENT, "no object with id"),
        ([Action("PUTIN", (IDS["cup"],))], FailureKind.INVALID_ARGUMENT, "takes 2"),
        ([Action("GRAB", (IDS["cup"],), ("apple",))], FailureKind.INVALID_ARGUMENT, "is a <cup>"),
    ],
)
def test_failure_kinds_in_the_kitchen(actions, kind, words):
    world, results = _run(actions)
    last = results[-1]
    assert not last.success and last.kind is kind, last.message
    assert words in last.message
    assert last.message.startswith(last.action.script({n: i.class_name for n, i in world.scene.index.nodes.items()}))


@pytest.mark.parametrize("name", sorted(HAND_BUILT))
def test_infeasible_hand_built_scenes(name):
    hb = HAND_BUILT[name](np.random.default_rng(0))
    world = World.from_spec(hb.spec)
    if hb.base is not None:
        rb = world.scene.index.robot
        for j, v in zip(("base_x", "base_y", "base_yaw"), hb.base, strict=True):
            world.data.qpos[rb.joint_qpos_adr[j]] = v
            world.data.ctrl[rb.actuator_ids[j]] = v
        mujoco.mj_forward(world.model, world.data)
    ex = SkillExecutor(world)
    for a in hb.setup:
        assert ex.execute(a).success
    result = ex.execute(hb.action)
    assert result.kind.value == hb.expected, result.message


@pytest.mark.parametrize("node", ["towel", "cup", "milk"])
def test_walk_brings_the_symbolic_neighbourhood_within_reach(node):
    """After WALK to a prop, the robot is physically CLOSE to everything the symbolic WALK makes it
    CLOSE to: the prop, what it stands on or in, and the other things there (a towel at one end of a
    long counter with a microwave at the other; a cup among other props; milk inside a fridge)."""
    world, results = _run([Action("WALK", (IDS[node],))])
    assert results[-1].success, results[-1].message
    state = world.state()
    near = [n for n in neighbourhood(state, IDS[node]) if state.nodes[n].kind in ("prop", "fixture")]
    assert len(near) >= 2
    assert [n for n in near if not state.has(ROBOT, "CLOSE", n)] == []


def test_path_blocked_behind_a_closed_door():
    d = SceneDraft("doors", rooms=[("kitchen", 4.0, 4.0), ("bedroom", 4.0, 4.0)], door_between=True, door_states={"CLOSED"})
    world = World.from_spec(d.finish())
    result = SkillExecutor(world).execute(Action("WALK", (d.room_id(1),)))
    assert result.kind is FailureKind.PATH_BLOCKED, result.message
    assert result.message == f"[WALK] <bedroom> ({d.room_id(1)}) failed: no collision-free path leads there."


def test_physics_blow_up_is_a_typed_failure():
    world = World.from_spec(SPEC)
    ex = SkillExecutor(world)
    world.data.qvel[world.scene.index.props[IDS["book"]].dof_adr] = 1e9  # corrupt the state
    result = ex.execute(Action("WALK", (IDS["fridge"],)))
    assert result.kind is FailureKind.PHYSICS_UNSTABLE and "unstable" in result.message


def test_time_budget_gives_timeout():
    config = SkillConfig(budgets=(("navigate", 0.5), ("default", 0.5)))
    _, results = _run([Action("WALK", (IDS["sofa"],))], config)
    assert results[-1].kind is FailureKind.TIMEOUT


def test_same_seed_same_result():
    a, ra = _run([Action("GRAB", (IDS["apple"],))])
    b, rb = _run([Action("GRAB", (IDS["apple"],))])
    assert ra[-1].success and rb[-1].success
    assert np.array_equal(a.data.qpos, b.data.qpos)
    assert ra[-1].sim_steps == rb[-1].sim_steps


def test_prop_at_the_back_of_a_counter_is_grasped_leaning_and_put_down_upright():
    """A pear 0.45 m deep on a counter is out of a level top grasp's reach: GRAB leans the gripper
    away from the robot, and PUTBACK leans it the same way, so the pear stands as it stood."""
    d = SceneDraft("deep_counter", rooms=[("kitchen", 4.0, 4.0)])
    counter = d.add_fixture("kitchencounter", 2.0, 0.36, FACING["+y"])
    table = d.add_fixture("kitchentable", 2.0, 2.6)
    pear = d.add_prop("pear", on=counter, at=(0.0, -0.15))
    d.place_robot(2.0, 1.5, -math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    depth = 0.66 - float(world.data.xpos[world.scene.index.props[pear].body_id][1])
    assert depth > 0.4
    for action in (Action("WALK", (pear,)), Action("GRAB", (pear,))):
        result = ex.execute(action)
        assert result.success, result.message
    assert ex.ctx.held.tilt == pytest.approx(TILTED_GRASP)
    for action in (Action("WALK", (table,)), Action("PUTBACK", (pear, table))):
        result = ex.execute(action)
        assert result.success, result.message
    up = world.data.xmat[world.scene.index.props[pear].body_id].reshape(3, 3)[:, 2]
    assert up[2] > math.cos(math.radians(15)), up
    assert world.state().has(pear, "ON", table)


def test_fingers_open_only_as_wide_as_the_neighbouring_prop_allows():
    """A candy bar 4 cm from a book, side by side along the way the fingers close: opened as wide
    as usual, a finger would come down on the book. GRAB narrows the opening, takes the bar and
    leaves the book where it lay."""
    d = SceneDraft("neighbours", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.0)
    bar = d.add_prop("candybar", on=table, at=(0.0, -0.2))
    book = d.add_prop("book", on=table, at=(0.118, -0.2))
    d.place_robot(2.0, 1.0, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    assert ex.execute(Action("WALK", (bar,))).success
    placement = world.reader.placement_of(world.data, bar)
    plan = plan_grasp(ex.ctx, bar, table, "top", placement.body_id, placement)
    assert plan.opening < 0.5 * 0.036 + 0.025 - 1e-6  # narrower than the default opening
    book_at = world.data.xpos[world.scene.index.props[book].body_id].copy()
    result = ex.execute(Action("GRAB", (bar,)))
    assert result.success, result.message
    assert bar in world.state().held()
    assert float(np.linalg.norm(world.data.xpos[world.scene.index.props[book].body_id] - book_at)) < 0.01


def test_the_gripper_crosses_above_a_taller_prop_on_its_way_to_the_grasp():
    """A cupcake behind a box of crackers, seen from the robot: crossing to it at the height that
    clears only the cupcake, a finger would tip the crackers onto it and the cupcake would be
    taken lying on its side (it then rolled out of a fridge). GRAB crosses above the crackers."""
    d = SceneDraft("tall_neighbour", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.0)
    d.place_robot(2.0, 1.0, math.pi / 2)
    cupcake = d.add_prop("cupcake", on=table, at=(0.0, 0.05))
    crackers = d.add_prop("crackers", on=table, at=(-0.04, 0.21))  # on the side WALK approaches from
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    crackers_body = world.scene.index.props[crackers].body_id
    crackers_at = world.data.xpos[crackers_body].copy()
    for action in (Action("WALK", (cupcake,)), Action("GRAB", (cupcake,))):
        result = ex.execute(action)
        assert result.success, result.message
    up = world.data.xmat[world.scene.index.props[cupcake].body_id].reshape(3, 3)[:, 2]
    assert up[2] > math.cos(math.radians(15)), up  # held upright
    assert float(np.linalg.norm(world.data.xpos[crackers_body] - crackers_at)) < 0.01
    assert world.data.xmat[crackers_body].reshape(3, 3)[2, 2] > math.cos(math.radians(10))  # still standing


def test_a_prop_as_wide_as_the_gripper_opens_is_grasped_beside_a_neighbour():
    """A plate with a cup beside it: the fingers cannot open any narrower round the plate, so the
    neighbour leaves the opening as it is (before, `fit_fingers` raised IndexError here)."""
    d = SceneDraft("wide_neighbour", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.0)
    plate = d.add_prop("plate", on=table, at=(0.0, -0.2))
    d.add_prop("cup", on=table, at=(0.12, -0.2))
    d.place_robot(2.0, 1.0, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    assert ex.execute(Action("WALK", (plate,))).success
    result = ex.execute(Action("GRAB", (plate,)))
    assert result.success, result.message
    assert plate in world.state().held()


def test_a_door_a_finger_pushed_while_the_gripper_closed_on_it_is_taken_again():
    """House 11's microwave, open, its handle out of reach: closing on the door's free edge, one
    finger meets the leaf first and swings it from 90 % to fully open, out of the other finger's
    reach. CLOSE takes the edge again where the door came to rest, and shuts it."""
    from embodied.scene.generator import generate_house
    from embodied.tasks.spec import StateEdit, apply_edits

    house = generate_house(11)
    (microwave,) = [f.id for f in house.fixtures if f.class_name == "microwave"]
    world = World.from_spec(apply_edits(house, (StateEdit(microwave, "OPEN"),)))
    world.settle(1.0)
    ex = SkillExecutor(world)
    for action in (Action("WALK", (microwave,)), Action("CLOSE", (microwave,))):
        result = ex.execute(action)
        assert result.success, result.message
    assert "CLOSED" in world.state().nodes[microwave].states


def test_a_full_cabinet_takes_an_object_held_as_the_free_spot_assumed():
    """House 18's bathroom cabinet, with a face cream added to its props: the base stops
    beside the opening, and held across that diagonal reach the bar of soap fits nowhere. PUTIN
    keeps it turned square to the opening, as the free spot was found, and the wrist makes up the
    rest (before, the skill gave NO_SPACE)."""
    from embodied.scene.generator import generate_house
    from embodied.tasks.dataset import door_edits
    from embodied.tasks.spec import AddProp, apply_edits

    house = generate_house(18)
    cabinets = [f for f in house.fixtures if f.class_name == "bathroomcabinet"]
    cabinet = max(cabinets, key=lambda f: sum(p.host_id == f.id for p in house.props))  # the fuller of the two bathrooms' cabinets
    (soap,) = [p.id for p in house.props if p.class_name == "barsoap" and p.room_id == cabinet.room_id]
    edits = (*door_edits(house), AddProp(900, "facecream", cabinet.id, "INSIDE"))  # room doors open, as in every task
    world = World.from_spec(apply_edits(house, edits))
    world.settle(1.0)
    cabinet = cabinet.id
    ex = SkillExecutor(world)
    for action in (Action("WALK", (cabinet,)), Action("OPEN", (cabinet,)), Action("WALK", (soap,)), Action("GRAB", (soap,)),
                   Action("WALK", (cabinet,)), Action("PUTIN", (soap, cabinet))):  # fmt: skip
        result = ex.execute(action)
        assert result.success, result.message
    assert world.state().has(soap, "INSIDE", cabinet)


def test_spots_behind_a_standing_prop_rank_after_those_with_a_clear_way_in():
    """A milk carton at the front of an open cabinet, a wine glass held from above: the glass
    would pass the carton's top by less than nothing on its way to a spot behind it (in house 17
    a bowl knocked a glass out of a cabinet that way). Spots in that lane rank last."""
    from skills.placing import held_geometry, placement_spots, spots_to_try, target_regions

    d = SceneDraft("lane", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.6)
    cabinet = d.add_fixture("kitchencabinet", 2.0, 0.34, FACING["+y"], states={"OPEN"})
    milk = d.add_prop("milk", inside=cabinet, at=(0.0, 0.2))  # its front edge 2.7 cm behind the opening
    glass = d.add_prop("wineglass", on=table, at=(0.0, -0.25))
    d.place_robot(2.0, 1.4, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("WALK", (glass,)), Action("GRAB", (glass,)), Action("WALK", (cabinet,))):
        assert ex.execute(action).success
    ctx = ex.ctx
    regions = target_regions(ctx, cabinet, "INSIDE")
    spots = placement_spots(ctx, regions, held_geometry(ctx), {r.name: ctx.base_pose().xy for r in regions})
    milk_xy = world.data.xpos[world.scene.index.props[milk].body_id][:2]

    def behind(xy) -> bool:  # the front is +y: directly behind the carton, overlapping it across the lane
        return abs(float(xy[0] - milk_xy[0])) < 0.035 + 0.035 and float(xy[1] - milk_xy[1]) < -0.05

    assert any(behind(s.position) for s in spots)  # there is room behind it
    tried = [s.position for s in spots_to_try(spots)]  # the spots PUTIN tries, in order
    assert tried and not any(behind(p) for p in tried), tried


def test_a_round_prop_beside_a_drawer_wall_is_taken_with_the_fingers_along_the_reach():
    """A face cream jar 2.7 cm from the side wall of an open nightstand drawer: closing across the
    reach, one finger comes down on the wall and the arm is stopped (in house 19, 9 cm above the
    jar). GRAB closes along the reach instead, where both fingers come down clear."""
    d = SceneDraft("drawer_wall", rooms=[("bedroom", 4.0, 4.0)])
    nightstand = d.add_fixture("nightstand", 2.0, 0.27, FACING["+y"], states={"OPEN"})
    jar = d.add_prop("facecream", inside=nightstand, region="drawer", at=(-0.145, 0.0))  # 2.7 cm from the wall
    d.place_robot(2.0, 1.4, -math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("WALK", (jar,)), Action("GRAB", (jar,))):
        result = ex.execute(action)
        assert result.success, result.message
    assert jar in world.state().held()


def test_a_long_object_that_fits_only_across_a_shallow_cabinet_is_put_in_across():
    """A toothbrush (18 cm) held from above goes into a bathroom cabinet whose middle is lined
    with jars: lengthwise along the reach it fits nowhere, so PUTIN puts it in across, the
    fingers closing along the reach (house 0's cabinet gave NO_SPACE)."""
    d = SceneDraft("shallow_cabinet", rooms=[("bathroom", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.6)
    cabinet = d.add_fixture("bathroomcabinet", 2.0, 0.3, FACING["+y"], states={"OPEN"})
    for u in (-0.13, -0.045, 0.045, 0.13):
        d.add_prop("facecream", inside=cabinet, at=(u, 0.0))
    brush = d.add_prop("toothbrush", on=table, at=(0.0, -0.25), yaw=math.pi / 2)
    d.place_robot(2.0, 1.4, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("WALK", (brush,)), Action("GRAB", (brush,)), Action("WALK", (cabinet,)), Action("PUTIN", (brush, cabinet))):
        result = ex.execute(action)
        assert result.success, result.message
    assert world.state().has(brush, "INSIDE", cabinet)


@pytest.mark.parametrize("kind", ["FACING", "POINTED", "TOUCHED", "PUSHED", "PULLED"])
def test_the_bench_motion_checks_fail_when_the_skill_did_nothing(kind):
    """`bench skills` holds TURNTO, POINTAT, TOUCH, PUSH and PULL to what their motion did: with
    no motion at all (the robot faces the table, the tv stands to its right), every check fails."""
    from embodied.bench.skill_trials import Trial, check

    world = World.from_spec(SPEC)
    node = IDS["tv"] if kind == "FACING" else IDS["book"]
    trial = Trial(kind.lower(), 0, Action("TOUCH", (node,)), check=(kind, node))
    log = MotionLog(world, node)
    world.step(10)
    log(world, "")
    assert not check(world, trial, log)
    with pytest.raises(ValueError, match="needs the MotionLog"):
        check(world, trial)


def test_open_leaves_the_robot_close_to_what_lies_at_the_far_side_of_the_shelf():
    """A cup at the hinge-side end of a closed cabinet's shelf: the door's arc takes the base half a
    metre back and aside, out of CLOSE range of the cup. OPEN steps back in, so the GRAB the
    symbolic executor allows straight after it is not refused as not close."""
    d = SceneDraft("far_side", rooms=[("kitchen", 4.0, 4.0)])
    cabinet = d.add_fixture("kitchencabinet", 2.0, 0.34, FACING["+y"], states={"CLOSED"})
    cup = d.add_prop("cup", inside=cabinet, at=(0.3, 0.0))
    d.place_robot(2.0, 1.6, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("WALK", (cabinet,)), Action("OPEN", (cabinet,))):
        assert ex.execute(action).success
    assert world.state().has(ROBOT, "CLOSE", cup)
    result = ex.execute(Action("GRAB", (cup,)))
    assert result.success, result.message


def test_wipe_by_a_microwave_finds_a_patch_the_palm_can_get_down_to():
    """A sponge wiped on a counter beside a microwave: the patch the object alone fits next to
    the microwave leaves the palm above it against the microwave (stopped by it here; 2.5 cm short
    of the counter, by its door handle, in fresh house 371731414). WIPE takes a patch with room
    for the palm (and would back out and try another), and the counter comes out clean."""
    d = SceneDraft("wipe_by_microwave", rooms=[("kitchen", 4.3, 4.4)])
    counter = d.add_fixture("kitchencounter", 0.36, 3.4, FACING["+x"], states={"DIRTY"})
    d.add_fixture("microwave", 0.29, 3.47, FACING["+x"], mounted_on=counter, states={"CLOSED", "OFF"})
    sponge = d.add_prop("washingsponge", on=counter, at=(0.4, 0.04))
    d.place_robot(1.3, 3.0, math.pi)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("WALK", (sponge,)), Action("GRAB", (sponge,)), Action("WALK", (counter,)), Action("WIPE", (counter,))):
        result = ex.execute(action)
        assert result.success, (action.verb, result.message)
    assert "CLEAN" in world.state().nodes[counter].states


def test_close_takes_the_door_another_way_when_the_arm_gets_stuck_on_its_way_to_the_handle(monkeypatch):
    """The base pose for a handle is chosen by offline IK; from there the arm may still get stuck
    on its way to the handle (by the fridge's own side, fresh house 1139884534). CLOSE then folds
    the arm and takes the next way to hold the door (the leaf's edge, or the handle from a base
    pose further off) instead of giving up."""
    import skills.articulation as articulation

    calls = []

    def stuck_once(ctx, target, phase, **kw):
        calls.append(phase)
        if len(calls) == 1:
            raise articulation.SkillFailure(FailureKind.UNREACHABLE, phase, "the arm cannot reach the required pose")
        return real_transfer(ctx, target, phase, **kw)

    real_transfer = articulation.transfer
    world = World.from_spec(SPEC)
    ex = SkillExecutor(world)
    fridge = IDS["fridge"]
    for action in (Action("WALK", (fridge,)), Action("OPEN", (fridge,))):
        assert ex.execute(action).success
    monkeypatch.setattr(articulation, "transfer", stuck_once)
    result = ex.execute(Action("CLOSE", (fridge,)))
    assert result.success, result.message
    assert len(calls) >= 2 and has_state(world, fridge, "CLOSED")


def test_a_remote_put_on_a_nightstand_leaves_room_for_a_book_either_way_round():
    """Two things for one small nightstand: the remote control goes down aside, not in the middle
    of the front where the spot ranking put it for reach, so a square the size of a book with its
    clearance (22 cm) stays free for the next object, whichever way the arm will hold it (a fresh
    house's nightstand gave NO_SPACE for the book brought after the remote)."""
    from embodied.state.readout import world_aabb

    d = SceneDraft("two_for_a_nightstand", rooms=[("bedroom", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.6)
    nightstand = d.add_fixture("nightstand", 2.0, 0.27, FACING["+y"], states={"CLOSED"})
    remote = d.add_prop("remotecontrol", on=table, at=(-0.2, -0.25))
    d.place_robot(2.0, 1.4, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (
        Action("WALK", (remote,)),
        Action("GRAB", (remote,)),
        Action("WALK", (nightstand,)),
        Action("PUTBACK", (remote, nightstand)),
    ):
        result = ex.execute(action)
        assert result.success, result.message
    assert world.state().has(remote, "ON", nightstand)
    (top,) = [r for r in world.scene.index.regions_of(nightstand) if r.kind == "surface"]
    m, dd = world.model, world.data
    center = dd.xpos[top.body_id] + dd.xmat[top.body_id].reshape(3, 3) @ top.center
    lo, hi = world_aabb(m, dd, world.scene.index.props[remote].geom_ids)
    side, step = 0.22, 0.005
    xs = np.arange(center[0] - top.half[0], center[0] + top.half[0] - side + 1e-9, step)
    ys = np.arange(center[1] - top.half[1], center[1] + top.half[1] - side + 1e-9, step)
    clear = [(x, y) for x in xs for y in ys if x >= hi[0] or x + side <= lo[0] or y >= hi[1] or y + side <= lo[1]]
    assert clear, f"no {side} m square left beside the remote at x {lo[0]:.3f}..{hi[0]:.3f}, y {lo[1]:.3f}..{hi[1]:.3f}"


def test_a_fridge_door_that_swings_along_a_side_wall_opens_and_stays_open():
    """A fridge in a corner, hinged on the side wall, with a stove 1.55 m across its front: the
    base following the handle's arc squeezes between the wall and the leaf. It keeps its footprint
    off the wall (unchecked while the leaf moved, it was pinned between wall and leaf at 64 %), and
    steps back from the leaf before folding the arm (the fold's fingers swung it back to 66 %)."""
    from embodied.scene.draft import WALL_THICKNESS

    d = SceneDraft("fridge_in_a_corner", rooms=[("kitchen", 4.0, 4.4)])
    east, north = 4.0 - WALL_THICKNESS / 2, 4.4 - WALL_THICKNESS / 2
    fridge = d.add_fixture("fridge", east - 0.435, north - 0.36, FACING["-y"], states={"CLOSED"})
    d.add_fixture("stove", east - 0.335, north - 2.66, FACING["-x"], states={"CLOSED", "OFF"})
    d.fixtures[-1].mirrored = True
    d.place_robot(1.5, 2.0, 0.0)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("WALK", (fridge,)), Action("OPEN", (fridge,))):
        result = ex.execute(action)
        assert result.success, (action.verb, result.message)
    door = world.scene.index.articulations[fridge][0]
    assert door.open_fraction(world.data.qpos) >= SkillConfig().open_success_fraction


def test_a_plate_put_in_a_sink_leaves_the_front_of_the_basin_for_the_cup_after_it():
    """A plate and then a cup into one sink: the plate goes in aside, not in the middle of the
    front where reach alone put it, so the cup too goes in at the front of the basin (behind the
    plate it was at the back, beyond the arm's reach in a fresh house). The room wanted is a
    dish's, not a book's: with a book's, the cup itself was sent to the back to keep it."""
    from embodied.state.readout import world_aabb

    d = SceneDraft("sink_for_two", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 2.0, 2.4)
    sink = d.add_fixture("sink", 2.0, 0.35, FACING["+y"])
    plate = d.add_prop("plate", on=table, at=(-0.2, -0.2))
    cup = d.add_prop("cup", on=table, at=(0.2, -0.2))
    d.place_robot(2.0, 1.4, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    for action in (Action("GRAB", (plate,)), Action("WALK", (sink,)), Action("PUTIN", (plate, sink)), Action("WALK", (cup,)),
                   Action("GRAB", (cup,)), Action("WALK", (sink,)), Action("PUTIN", (cup, sink))):  # fmt: skip
        result = ex.execute(action)
        assert result.success, (action.verb, result.message)
    (basin,) = [r for r in world.scene.index.regions_of(sink) if r.kind == "interior"]
    dd = world.data
    center, rot = dd.xpos[basin.body_id] + dd.xmat[basin.body_id].reshape(3, 3) @ basin.center, dd.xmat[basin.body_id].reshape(3, 3)
    for prop in (plate, cup):
        lo, hi = world_aabb(world.model, dd, world.scene.index.props[prop].geom_ids)
        depth = float((0.5 * (lo + hi) - center) @ rot[:, 1])  # along the sink's front (+): m ahead of the basin's middle
        assert depth > 0.0, f"{world.scene.index.nodes[prop].class_name} put {-depth:.3f} m behind the basin's middle"


def test_a_grab_whose_fingers_close_on_a_neighbour_names_it():
    """A mug behind a bag of chips in a kitchen cabinet: a grasp's approach is not checked for
    props in the fingers' way (a known limitation), and a finger closes on the chips. The failure
    names them, so the feedback tells a planner what is in the way (it said the gripper closed with
    one finger, or neither, on the mug). Once grasps go round neighbours, this set-up should succeed."""
    d = SceneDraft("chips_in_the_way", rooms=[("kitchen", 4.0, 4.0)])
    cabinet = d.add_fixture("kitchencabinet", 2.0, 0.34, FACING["+y"], states={"OPEN"})
    mug = d.add_prop("mug", inside=cabinet, at=(0.0, -0.02))
    chips = d.add_prop("chips", inside=cabinet, at=(0.0, 0.09))
    d.place_robot(2.0, 1.6, math.pi / 2)
    world = World.from_spec(d.finish())
    ex = SkillExecutor(world)
    assert ex.execute(Action("WALK", (cabinet,))).success
    result = ex.execute(Action("GRAB", (mug,)))
    assert not result.success and result.kind is FailureKind.GRASP_FAILED, result.message
    assert f"<chips> ({chips})" in result.message and "in the way" in result.message, result.message
