"""Does an imported apartment hold in physics? Props settle, and the physics reads back their edges.

`check_apartment` builds the scene, simulates `SETTLE_SECONDS` with the robot idle, and measures
each prop's drift (settled: under `SETTLED_DRIFT`) and whether the state readout finds each
imported ON / INSIDE edge (prop, relation, host) where the import put it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from embodied.physics.world import World
from embodied.scene.spec import PLACEMENTS
from embodied.virtualhome.importer import ImportedApartment

SETTLE_SECONDS = 2.0
SETTLED_DRIFT = 0.01  # m


@dataclass
class PhysicsCheck:
    scene: str
    props: int
    settled: int
    relations_read_back: int  # of the `props` imported ON / INSIDE edges, one per prop
    stable: bool
    unsettled: list[dict] = field(default_factory=list)  # {node, class, drift_m}
    relations_missed: list[dict] = field(default_factory=list)  # {node, class, relation, host, read}

    @property
    def settled_fraction(self) -> float:
        return self.settled / self.props if self.props else 1.0

    @property
    def relation_agreement(self) -> float:
        return self.relations_read_back / self.props if self.props else 1.0


def check_apartment(apartment: ImportedApartment, seconds: float = SETTLE_SECONDS) -> PhysicsCheck:
    scene = apartment.scene
    world = World.from_spec(scene)
    start = world.prop_positions()
    report = world.settle(seconds)
    drift = np.linalg.norm(world.prop_positions() - start, axis=1) if len(start) else np.zeros(0)
    order = list(world.scene.index.props)  # node ids in the order prop_positions lists them
    classes = {p.id: p.class_name for p in scene.props}
    unsettled = [
        {"node": n, "class": classes[n], "drift_m": round(float(d), 4)} for n, d in zip(order, drift, strict=True) if not d < SETTLED_DRIFT
    ]
    state = world.state()
    missed = []
    for p in scene.props:
        if not state.has(p.id, p.relation, p.host_id):
            read = [(r, t) for r in PLACEMENTS for t in state.targets(p.id, r) if state.nodes[t].kind != "room"]
            missed.append({"node": p.id, "class": p.class_name, "relation": p.relation, "host": p.host_id, "read": read})
    return PhysicsCheck(
        scene.name, len(scene.props), len(scene.props) - len(unsettled), len(scene.props) - len(missed),
        report.stable, unsettled, missed,
    )  # fmt: skip
