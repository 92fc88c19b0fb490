"""Skill trials for `embodied bench skills`: what a trial is, how its start is set up and how its
postcondition is read back from physics; the hand-built scenes of infeasible trials. Trials are
drawn in generated houses by `embodied.bench.trial_draws`.

A trial is data: the house seed (or a hand-built scene), joint edits that set the initial state,
a base pose to start from, setup actions that must succeed first (GRAB before PUTIN), the action
under test, the expected `FailureKind`, and the postcondition read back from physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from embodied.physics.world import World
from embodied.scene.catalog import fixture_class
from embodied.scene.draft import FACING, SceneDraft
from embodied.scene.generator import generate_house
from embodied.scene.geometry import JointKind
from embodied.scene.spec import PLACEMENTS, Relation, SceneSpec
from skills.actions import Action
from skills.postconditions import FACING_TOLERANCE, POINTING_TOLERANCE, SHOVE_MIN, MotionLog, heading_error

FEASIBLE_BUCKETS = ("navigate", "grab", "putback", "putin", "open", "close", "switchon", "switchoff",
                    "turnto", "pointat", "touch", "push", "pull", "drop", "putobjback", "wipe", "symbolic")  # fmt: skip


@dataclass(frozen=True)
class Trial:
    bucket: str
    seed: int
    action: Action
    scene: str = "house"  # or the name of a hand-built scene in HAND_BUILT
    setup: tuple[Action, ...] = ()
    base: tuple[float, float, float] | None = None
    joints: tuple[tuple[int, str, float], ...] = ()  # (node, 'articulation' | 'switch', joint value)
    expected: str = "NONE"
    check: tuple = ()
    note: str = ""
    extra: dict = field(default_factory=dict, compare=False)


# ---- scene access ------------------------------------------------------------------------------
def load_scene(trial: Trial) -> SceneSpec:
    if trial.scene == "house":
        return generate_house(trial.seed)
    return HAND_BUILT[trial.scene](np.random.default_rng(trial.seed)).spec


def prepare(world: World, trial: Trial) -> None:
    """Reset `world` and apply the trial's joint edits and base pose."""
    world.reset()
    idx, d = world.scene.index, world.data
    for node, kind, value in trial.joints:
        if kind == "articulation":
            art = idx.articulations[node][0]
            if art.kind == JointKind.SLIDE:  # a drawer pulled out carries its contents along (teleported joints do not)
                inside = [p for p in idx.props if (r := world.reader.placement_of(d, p)) is not None and r.body_id == art.body_id]
                shift = d.xaxis[art.joint_id] * (value - float(d.qpos[art.qpos_adr]))
                for p in inside:
                    d.qpos[idx.props[p].qpos_adr : idx.props[p].qpos_adr + 3] += shift
            d.qpos[art.qpos_adr] = value
        else:
            d.qpos[idx.switches[node].qpos_adr] = value
    if trial.base is not None:
        rb = idx.robot
        for j, v in zip(("base_x", "base_y", "base_yaw"), trial.base, strict=True):
            d.qpos[rb.joint_qpos_adr[j]] = v
            d.ctrl[rb.actuator_ids[j]] = v
    mujoco.mj_forward(world.model, d)
    world.step(100)  # let opened drawers carry their contents and everything settle


def check(world: World, trial: Trial, log: MotionLog | None = None) -> bool:
    """Postcondition of a feasible trial, read from physics; `log` watched the trial's action
    (needed for FACING, POINTED, TOUCHED, PUSHED and PULLED)."""
    if not trial.check:
        return True
    kind, *args = trial.check
    if kind in MOTION_CHECKS:
        if log is None:
            raise ValueError(f"check {kind} needs the MotionLog that watched the action")
        return MOTION_CHECKS[kind](world, log)
    s = world.state()
    if kind == "ROOM":
        return s.room_of(s.robot_id) == args[0]
    if kind == Relation.CLOSE:
        return s.has(s.robot_id, Relation.CLOSE, args[0])
    if kind == Relation.HOLDS:
        return args[0] in s.held()
    if kind == "NOT_HELD":
        return args[0] not in s.held()
    if kind in PLACEMENTS:
        return s.has(args[0], kind, args[1])
    if kind == "STATE":
        return args[1] in s.states_of(args[0])
    raise ValueError(f"unknown check {kind}; valid checks: ROOM, CLOSE, HOLDS, NOT_HELD, ON, INSIDE, STATE, {', '.join(MOTION_CHECKS)}")


# Checks of skills that change no predicate: what their motion did to the object, from `skills.postconditions`.
MOTION_CHECKS = {
    "FACING": lambda w, log: heading_error(w, log.node) <= FACING_TOLERANCE,
    "POINTED": lambda w, log: log.min_pointing_error <= POINTING_TOLERANCE,
    "TOUCHED": lambda w, log: log.touched,
    "PUSHED": lambda w, log: log.radial_shift() >= SHOVE_MIN,
    "PULLED": lambda w, log: log.radial_shift() <= -SHOVE_MIN,
}


# ---- hand-built infeasible scenes --------------------------------------------------------------
@dataclass(frozen=True)
class HandBuilt:
    """A scene built by hand around one action that must fail as `expected` (a FailureKind name)."""

    spec: SceneSpec
    action: Action
    expected: str
    setup: tuple[Action, ...] = ()
    base: tuple[float, float, float] | None = None


def corner_table(rng: np.random.Generator) -> HandBuilt:
    """A table boxed into a corner by cabinets: a prop in its far corner is out of the arm's reach."""
    d = SceneDraft("corner_table", rooms=[("kitchen", 4.0, 4.0)])
    table = d.add_fixture("kitchentable", 0.7, 3.3, math.pi / 2)  # long side along the west wall
    d.add_fixture("kitchencabinet", 1.55, 3.65, FACING["-y"])
    d.add_fixture("kitchencabinet", 2.37, 3.65, FACING["-y"])
    prop = d.add_prop(str(rng.choice(["cup", "mug", "apple"])), on=table, at=(0.5, 0.3))
    return HandBuilt(d.finish(), Action("GRAB", (prop,)), "UNREACHABLE", base=(1.45, 3.0, math.pi))


def crowded_stand(rng: np.random.Generator) -> HandBuilt:
    """A nightstand whose top is fully covered: there is no space to put anything down."""
    d = SceneDraft("crowded_stand", rooms=[("bedroom", 4.0, 4.0)])
    stand = d.add_fixture("nightstand", 2.0, 0.27, FACING["+y"])
    table = d.add_fixture("coffeetable", 2.0, 2.4)
    for u in (-0.15, 0.0, 0.15):
        for v in (-0.11, 0.06):
            d.add_prop("cereal", on=stand, at=(u, v))
    prop = d.add_prop(str(rng.choice(["cup", "book", "apple"])), on=table, at=(0.0, -0.12))
    d.place_robot(2.0, 1.45, -math.pi / 2)
    return HandBuilt(d.finish(), Action("PUTBACK", (prop, stand)), "NO_SPACE", setup=(Action("GRAB", (prop,)), Action("WALK", (stand,))))


def obstructed_cabinet(rng: np.random.Generator) -> HandBuilt:
    """A cabinet whose door swings into a chair standing just in front of its hinge: BLOCKED
    after some 35 degrees, while the handle side stays free for the robot."""
    d = SceneDraft("obstructed_cabinet", rooms=[("bathroom", 4.0, 4.0)])
    cls = "bathroomcabinet"
    w, dep, _ = fixture_class(cls).size
    cab = d.add_fixture(cls, 2.0, 0.06 + dep / 2, FACING["+y"], states={"CLOSED"})
    hinge = (2.0 - w / 2, 0.06 + dep + 0.012)
    d.add_fixture("chair", hinge[0] - 0.025 + float(rng.uniform(-0.03, 0.03)), hinge[1] + 0.375, FACING["+y"])
    return HandBuilt(d.finish(), Action("OPEN", (cab,)), "BLOCKED", base=(2.0 + w / 2 + 0.15, 0.06 + dep + 0.55, -math.pi / 2))


HAND_BUILT = {"corner_table": corner_table, "crowded_stand": crowded_stand, "obstructed_cabinet": obstructed_cabinet}
