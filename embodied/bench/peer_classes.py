"""Why the symbolic executor and VirtualHome's disagree: one class per known cause, with its reason.

`classify_step` looks at the first step on which one executor failed and the other succeeded;
`classify_final` at plans both ran to the end whose final states differ. The reason strings are
what `embodied bench peer` prints and BENCHMARKS.md records.
"""

from __future__ import annotations

import re
from enum import Enum

from embodied.scene.spec import Relation

# VirtualHome needs a free hand for these verbs (its `_find_free_hand`), and has two hands.
VH_FREE_HAND_VERBS = frozenset({"GRAB", "OPEN", "PUSH", "PULL", "MOVE", "PLUGIN", "PLUGOUT", "CUT", "SQUEEZE"})


class Disagreement(Enum):
    """A class of disagreement; the value is its reason."""

    ONE_HAND = (
        "one-hand rule: the robot has one hand, so GRAB / OPEN / PUSH / PULL with the hand full fail; VirtualHome's character "
        "has two and uses the other"
    )
    HAND_NOT_CHECKED = (
        "one-hand rule: CLOSE, SWITCHON / SWITCHOFF and TOUCH need the robot's one hand free (its gripper does the pushing and "
        "pressing); VirtualHome checks no free hand for them"
    )
    SWITCH_WHILE_OPEN = "an open appliance cannot be switched on here (a door interlock); VirtualHome does not check it"
    SELF_TARGET = "PUTBACK / PUTIN of an object onto or into itself fails here; VirtualHome does not check it"
    PROPERTY_NOT_CHECKED = (
        "PUTBACK / PUTIN / WIPE need a surface / a container here and DRINK a DRINKABLE object; VirtualHome reads no SURFACES / "
        "CONTAINERS there and lets one DRINK from any RECIPIENT"
    )
    NOT_MOVABLE = "PUSH / PULL / TOUCH: here any fixture and any GRABBABLE or MOVABLE prop moves; VirtualHome's PULL needs MOVABLE"
    STATE_UNSET = (
        "OPEN / CLOSE / SWITCHON / SWITCHOFF / PLUGIN / PLUGOUT of a node with neither state of the pair: allowed here (only "
        "'already open' and the like are refused); VirtualHome needs the opposite state to be set"
    )
    CLOSENESS = (
        "CLOSE differs: here the robot is close to what its start is near (by distance), to everything on or in what it walked "
        "to (transitively) and to any room; VirtualHome adds its loose rule (a node CLOSE to, or ON, something the character is "
        "close to: a TV on the stand it starts by) and counts no room as close"
    )
    PUTOBJBACK_CHECKS = "PUTOBJBACK here only needs the object held; VirtualHome also needs the robot close to, and an open, origin"
    NOT_FACING = "LOOKAT / POINTAT / WATCH need a TURNTO first in VirtualHome (FACING); here facing is not tracked"
    OCCUPANCY = "VirtualHome limits how many things may be ON a seat or bed to SIT / LIE there (cushions count); here nothing does"
    CHARACTER_STATE = (
        "VirtualHome bug: it reads the character's states from the initial graph (`get_char_node` ignores changed nodes), so "
        "after SIT / LIE its STANDUP / SLEEP / WAKEUP still find the character standing"
    )
    PEER_RAISED = (
        "VirtualHome raised instead of failing: in 2.3.0 FIND of an object the character is not already close to calls "
        "`JoinedExecutor.execute` with arguments it does not take (TypeError)"
    )
    FLOOR = "a dropped object lies ON the floor of the robot's room here; VirtualHome leaves it only INSIDE the room"
    SEAT_EDGE = "SIT / LIE put VirtualHome's character ON the seat; here they only set SITTING / LYING on the robot"
    EFFECT = "both ran the plan to the end but the final ON / INSIDE / HOLDS / state facts differ"
    OTHER = "not classified; see the examples"

    @property
    def reason(self) -> str:
        return self.value


_PEER_STATE = re.compile(r"is not (open|closed|on|off|plugged_in|plugged_out) when")
_PEER_RULES: tuple[tuple[tuple[str, ...], Disagreement], ...] = (
    (("does not face", "is not facing"), Disagreement.NOT_FACING),
    (("is not movable",), Disagreement.NOT_MOVABLE),
    (("Too many things on",), Disagreement.OCCUPANCY),
    (("is not lying or sitting", "is not sitting", "is sitting when", "is lying when"), Disagreement.CHARACTER_STATE),
    (("is not close to",), Disagreement.CLOSENESS),
)
_OURS_RULES: tuple[tuple[tuple[str, ...], Disagreement], ...] = (
    (("is not a surface", "is not a container", "is not drinkable"), Disagreement.PROPERTY_NOT_CHECKED),
    (("on itself", "in itself"), Disagreement.SELF_TARGET),
    (("cannot be moved",), Disagreement.NOT_MOVABLE),
    (("is not close to",), Disagreement.CLOSENESS),
)


def classify_step(verb: str, ours_failed: bool, ours_message: str, peer_message: str, peer_raised: bool = False) -> Disagreement:
    """The class of a step that one executor failed (`ours_failed`: ours) and the other ran."""
    verb = verb.upper()
    if ours_failed:
        if "hand is full" in ours_message:
            return Disagreement.ONE_HAND if verb in VH_FREE_HAND_VERBS else Disagreement.HAND_NOT_CHECKED
        if verb == "SWITCHON" and ours_message.rstrip(".").endswith("is open"):
            return Disagreement.SWITCH_WHILE_OPEN
        return _match(ours_message, _OURS_RULES)
    if peer_raised:
        return Disagreement.PEER_RAISED
    if verb == "PUTOBJBACK":
        return Disagreement.PUTOBJBACK_CHECKS
    if _PEER_STATE.search(peer_message):
        return Disagreement.STATE_UNSET
    return _match(peer_message, _PEER_RULES)


def _match(message: str, rules: tuple[tuple[tuple[str, ...], Disagreement], ...]) -> Disagreement:
    return next((d for needles, d in rules if any(n in message for n in needles)), Disagreement.OTHER)


def classify_final(ours_only: set[tuple], peer_only: set[tuple], floors: set[int], robot: int) -> Disagreement:
    """The class of a final-state difference: facts only ours / only VirtualHome's have (rooms
    left out); `floors` are the floor node ids."""
    if all(f[0] == Relation.ON and f[2] in floors for f in ours_only) and not peer_only:
        return Disagreement.FLOOR
    if not ours_only and all(f[0] == Relation.ON and f[1] == robot for f in peer_only):
        return Disagreement.SEAT_EDGE
    return Disagreement.EFFECT
