"""`SceneQuery`: what task templates ask of a scene's symbolic state, and how objects are named
in titles ("kitchen table", not `kitchentable`)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from embodied.scene.catalog import PROP_CLASSES
from embodied.scene.spec import PLACEMENTS, Relation
from embodied.state.symbolic import SymbolicState
from embodied.tasks.spec import AddProp

DISPLAY_NAMES = {
    "kitchentable": "kitchen table", "kitchencounter": "kitchen counter", "kitchencabinet": "kitchen cabinet",
    "coffeetable": "coffee table", "tvstand": "TV stand", "tv": "TV", "tablelamp": "table lamp", "bathroomcabinet": "bathroom cabinet",
    "bathroomcounter": "bathroom counter", "washingmachine": "washing machine", "coffeemaker": "coffee maker",
    "nightstand": "nightstand", "dishbowl": "bowl", "waterglass": "glass", "wineglass": "wine glass", "cookingpot": "cooking pot",
    "coffeepot": "coffee pot", "bellpepper": "bell pepper", "candybar": "candy bar", "condimentbottle": "condiment bottle",
    "dishwashingliquid": "dish soap", "washingsponge": "sponge", "remotecontrol": "remote control", "cellphone": "phone",
    "barsoap": "bar of soap", "hairproduct": "hair product", "facecream": "face cream", "livingroom": "living room",
}  # fmt: skip


PLURAL_NAMES = frozenset({"bananas", "chips", "crackers"})  # display names that take a plural verb
PLURAL_VERBS = {"goes": "go", "is": "are", "belongs": "belong", "needs": "need"}  # the verbs task wordings put after a name


def display(class_name: str) -> str:
    return DISPLAY_NAMES.get(class_name, class_name)


def agreeing(text: str, names: list[str]) -> str:
    """`text` with the verb after each plural name in `names` made plural: "The bananas goes" -> "The bananas go"."""
    for name in (n for n in names if n in PLURAL_NAMES):
        for singular, plural in PLURAL_VERBS.items():
            text = text.replace(f"{name} {singular} ", f"{name} {plural} ").replace(f"{name} {singular}:", f"{name} {plural}:")
    return text


class SceneQuery:
    """Read-only helpers over one symbolic state, with a seeded generator for choices."""

    def __init__(self, state: SymbolicState, rng: np.random.Generator, seed: int = 0):
        self.state, self.rng, self.seed = state, rng, seed
        self.added: list[AddProp] = []  # props a template asked for that the scene lacks
        self._next_id = max(state.nodes) + 1

    def name(self, node: int) -> str:
        """How a person would say it so that it names this one object: "table lamp" when the house
        has one; "table lamp in the bedroom" when the house has one bedroom and it holds the only
        one; else "table lamp (197)". Props added by the template count, in their host's room."""
        cls, room = self._class_and_room(node)
        same = [n for n in [*self.state.nodes, *(a.id for a in self.added)] if self._class_and_room(n)[0] == cls]
        if len(same) == 1:
            return display(cls)
        alone_in_room = sum(self._class_and_room(n)[1] == room for n in same) == 1
        if room is not None and alone_in_room and self._one_room_of_its_kind(room):
            return f"{display(cls)} in the {self.room_name(node)}"
        return f"{display(cls)} ({node})"

    def _one_room_of_its_kind(self, room: int) -> bool:
        kind = self.state.nodes[room].class_name
        return sum(s.kind == "room" and s.class_name == kind for s in self.state.nodes.values()) == 1

    def _class_and_room(self, node: int) -> tuple[str, int | None]:
        new = next((a for a in self.added if a.id == node), None)
        if new is not None:
            return new.class_name, self.state.room_of(new.host)
        return self.state.nodes[node].class_name, self.state.room_of(node)

    def of_class(self, *classes: str) -> list[int]:
        return sorted(n for n, s in self.state.nodes.items() if s.class_name in classes)

    def props(self, classes: Iterable[str] | None = None, prop: str | None = None) -> list[int]:
        wanted = set(classes) if classes is not None else None
        return sorted(
            n
            for n, s in self.state.nodes.items()
            if s.kind == "prop" and (wanted is None or s.class_name in wanted) and (prop is None or prop in s.properties)
        )

    def hosts(self, node: int) -> list[int]:
        """What `node` is ON or INSIDE (rooms excluded)."""
        s = self.state
        return [h for r in PLACEMENTS for h in s.targets(node, r) if s.nodes[h].kind != "room"]

    def is_on_or_in(self, node: int, host: int) -> bool:
        return host in self.hosts(node)

    def room_name(self, node: int) -> str:
        room = self._class_and_room(node)[1]
        return display(self.state.nodes[room].class_name) if room is not None else "house"

    def may_hold(self, prop: int, host: int) -> bool:
        """The catalog lets this prop class stand on or in this host class."""
        return self.state.nodes[host].class_name in PROP_CLASSES[self.state.nodes[prop].class_name].hosts

    def pick(self, items: list[int], k: int = 1) -> list[int] | None:
        """`k` distinct items in a seeded random order, or None when there are fewer."""
        if len(items) < k:
            return None
        idx = self.rng.permutation(len(items))[:k]
        return [items[int(i)] for i in idx]

    def choice(self, options: list[str]) -> str:
        return options[int(self.rng.integers(len(options)))]

    def states(self, node: int) -> frozenset[str]:
        return self.state.nodes[node].states

    def spawn(self, classes: Iterable[str], avoid: int | None = None) -> int | None:
        """Ask for a new prop of one of `classes` on or in some fixture that may hold it (not
        `avoid`); returns its node id, or None when no fixture in the house can hold any of them.
        The `AddProp` edit is recorded in `added`; whether a spot is free is checked when it is applied."""
        options = []
        for cls in classes:
            for host in self.of_class(*PROP_CLASSES[cls].hosts):
                props = self.state.nodes[host].properties
                if host == avoid or self.state.nodes[host].kind != "fixture":
                    continue
                options += [(cls, host, r) for r, need in ((Relation.ON, "SURFACES"), (Relation.INSIDE, "CONTAINERS")) if need in props]
        if not options:
            return None
        cls, host, relation = options[int(self.rng.integers(len(options)))]
        node = self._next_id
        self._next_id += 1
        self.added.append(AddProp(node, cls, host, relation, self.seed))
        return node
