"""Why the importer leaves a VirtualHome node out of the physical scene: one reason per case."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Reason(Enum):
    """A reason a node is not in the physical scene; the value says why, for the import report."""

    STRUCTURE = "structure (walls, floors, ceilings, windows, doorjambs): rebuilt from the rooms' floor tiles, not imported"
    CHARACTER = "the character: the robot takes its place"
    NO_CLASS = "no catalog class for it (decor, clothes, or a class the robot's catalog does not model)"
    WALL_MOUNTED = "hangs on the wall above the floor, where no floor-standing catalog fixture can stand"
    NO_ROOM = "not inside any room the importer built"
    TOO_BIG = "larger than the room it is in"
    OVERLAP = "its footprint overlaps furniture kept in its place (chairs tucked under tables, fittings inside counters)"
    NO_HOST = "a mounted appliance or prop whose host (what it stands on or is in) is not in the scene"
    OUT_OF_REACH = "every spot its host offers is out of the robot arm's reach (a high shelf, a seat walled in by furniture)"
    NO_FIT = "no free spot for it on or in its host (too tall for the interior, or the region is full)"
    OUTSIDE_DOOR = "the front door, on an outside wall: it leads nowhere in the apartment"


@dataclass(frozen=True)
class LeftOut:
    node: int
    class_name: str
    reason: Reason
    detail: str = ""
