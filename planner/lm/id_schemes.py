"""The ids a language model reads and writes: the scene's own, or renamed by class.

A model trained from scratch cannot learn to copy arbitrary ids from a long scene listing in a
CPU budget: with ids relabelled at random it stays at a uniform guess over every id token. Under
the CLASS scheme every object's id is renamed, in the model's text only, to a number that stands
for its class and its rank within the class in this scene (`base(class) + rank`): the fridge is
always the same token, `in 242` says "in the second kitchen cabinet", and a plan's ids follow from
the classes and the objects the words pick out. Ranks are drawn at random while training (so that
telling two plates apart has to come from the words and the scene) and follow the scene's own id
order at inference. The renaming is a bijection per scene: what the model writes is mapped back to
the scene's ids before anyone else sees it. The model's text format is unchanged.

The MENTION scheme is the class scheme with the ranks canonicalised by the task's words (as entity
anonymisation in semantic parsing): the objects the title and description name by id come first
in their class, in the order named, then the hosts they stand on or in, then the rest (shuffled
while training, in id order at inference). "the table lamp (150)" is then the first table lamp,
and the nightstand holding "the candy bar (220)" the first nightstand, so that a plan's ids follow
from the words instead of from a lookup a small model does poorly. The map reads only what every
planner reads (the words and the scene), never the goal.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from enum import StrEnum

import numpy as np

from embodied.scene.spec import PLACEMENTS

LABELS = 1024  # ids below this are single tokens (`planner.lm.tokenizer.NUMBER_TOKENS`)
PER_CLASS = 14  # ranks reserved per known class; more objects of one class take spare ids
_ID = re.compile(r"\((\d+)\)")


class IdScheme(StrEnum):
    RAW = "raw"  # the scene's own ids (training may relabel them at random)
    CLASS = "class"  # base(class) + rank
    MENTION = "mention"  # base(class) + rank, objects the task's words name (and their hosts) ranked first


# The classes with id blocks of their own (base = 1 + PER_CLASS * position), in the order every checkpoint was
# trained with. Append only: a trained model knows the blocks by heart, so a class put in the middle (as a sorted
# catalog would) moves every block after it and the model reads ids it never saw. 73 blocks fill the 1,023 ids.
ID_CLASSES: tuple[str, ...] = (
    "apple", "bananas", "barsoap", "bathroomcabinet", "bathroomcounter", "bed", "bellpepper", "book", "bookshelf", "candybar",
    "cellphone", "cereal", "chair", "chicken", "chips", "coffeemaker", "coffeepot", "coffeetable", "computer", "condimentbottle",
    "cookingpot", "crackers", "cup", "cupcake", "desk", "dishbowl", "dishwasher", "dishwashingliquid", "facecream", "fridge",
    "hairproduct", "juice", "kitchencabinet", "kitchencounter", "kitchentable", "lime", "microwave", "milk", "mouse", "mug",
    "nightstand", "peach", "pear", "plate", "plum", "remotecontrol", "salmon", "sink", "sofa", "stove", "tablelamp", "toaster",
    "toilet", "toothbrush", "toothpaste", "towel", "tv", "tvstand", "washingmachine", "washingsponge", "waterglass", "wineglass",
    "bathroom", "bedroom", "kitchen", "livingroom", "floor", "door", "character",
    "closet", "faucet", "lightswitch", "radio",
)  # fmt: skip


def classes_of(manifest: dict) -> tuple[str, ...]:
    """The class table a checkpoint was trained with (checkpoints that do not record one: ID_CLASSES,
    whose order they were trained with)."""
    return tuple(manifest.get("id_classes") or ID_CLASSES)


def _base(cls: str, classes: tuple[str, ...]) -> int | None:
    return 1 + classes.index(cls) * PER_CLASS if cls in classes else None


@dataclass(frozen=True)
class IdMap:
    """scene id -> model id (a bijection over one scene's nodes)."""

    forward: dict[int, int]

    @property
    def inverse(self) -> dict[int, int]:
        return {v: k for k, v in self.forward.items()}

    def graph(self, g: dict) -> dict:
        f = self.forward
        return {**g, "nodes": [{**n, "id": f[int(n["id"])]} for n in g["nodes"]],
                "edges": [{**e, "from_id": f[int(e["from_id"])], "to_id": f[int(e["to_id"])]} for e in g["edges"]],
                "robot_id": f[int(g["robot_id"])]}  # fmt: skip

    def text(self, s: str) -> str:
        """Every `(id)` of `s` in model ids (an id of no node is left as it is)."""
        return _rename(s, self.forward)

    def back(self, s: str) -> str:
        """Every `(id)` of a model-written line in scene ids."""
        return _rename(s, self.inverse)

    def lines(self, lines, to_model: bool = True) -> tuple[str, ...]:
        return tuple(self.text(s) if to_model else self.back(s) for s in lines)


def _rename(s: str, mapping: dict[int, int]) -> str:
    return _ID.sub(lambda m: f"({mapping.get(int(m.group(1)), int(m.group(1)))})", s)


def class_ids(graph: dict, rng: np.random.Generator | None = None, first: tuple[int, ...] = (),
              classes: tuple[str, ...] = ID_CLASSES) -> IdMap:  # fmt: skip
    """The CLASS scheme's map for a scene: each node to base(class) + its rank within the class,
    ranks in id order (or shuffled with `rng`), except that the nodes of `first` lead their class
    in the order given. Unknown classes and ranks beyond PER_CLASS take the ids no class uses,
    lowest first."""
    by_class: dict[str, list[int]] = {}
    for n in sorted(graph["nodes"], key=lambda n: int(n["id"])):
        by_class.setdefault(n["class_name"], []).append(int(n["id"]))
    lead = {node: k for k, node in enumerate(dict.fromkeys(first))}
    forward: dict[int, int] = {}
    spill: list[int] = []
    for cls, ids in by_class.items():
        order = [ids[int(i)] for i in rng.permutation(len(ids))] if rng is not None else ids
        order = sorted(order, key=lambda node: lead.get(node, len(lead)))  # stable: the rest keep their order
        base = _base(cls, classes)
        for rank, node in enumerate(order):
            if base is not None and rank < PER_CLASS:
                forward[node] = base + rank
            else:
                spill.append(node)
    free = iter(sorted(set(range(1, LABELS)) - set(forward.values())))
    for node in spill:
        forward[node] = next(free, node + LABELS)  # beyond the single tokens only in a scene of over 1,000 nodes
    return IdMap(forward)


def random_ids(graph: dict, rng: np.random.Generator) -> IdMap:
    """Every node to a distinct random id below LABELS (the RAW scheme's training augmentation)."""
    ids = sorted(int(n["id"]) for n in graph["nodes"])
    new = rng.choice(np.arange(1, LABELS), size=len(ids), replace=False)
    return IdMap({old: int(n) for old, n in zip(ids, new, strict=True)})


def mentioned(graph: dict, *texts: str) -> tuple[int, ...]:
    """The scene's nodes that `texts` name by `(id)`, in the order named, then the hosts (ON or
    INSIDE) of those, in the same order: the MENTION scheme's leading ranks."""
    kind = {int(n["id"]): n.get("kind") for n in graph["nodes"]}
    named = [i for t in texts for i in map(int, _ID.findall(t)) if i in kind]
    host = {int(e["from_id"]): int(e["to_id"]) for e in graph["edges"]
            if e["relation_type"] in PLACEMENTS and kind.get(int(e["to_id"])) not in (None, "room")}  # fmt: skip
    hosts = [host[i] for i in named if i in host]
    return tuple(dict.fromkeys([*named, *hosts]))


def model_ids(scheme: IdScheme | str, graph: dict, rng: np.random.Generator | None = None, words: tuple[str, ...] = (),
              classes: tuple[str, ...] = ID_CLASSES) -> IdMap | None:  # fmt: skip
    """The map a model of `scheme` reads its scene through (None: the scene's ids as they are);
    `words` are the task's title and description, which the MENTION scheme ranks by; `classes` the
    model's class table (`classes_of` its manifest)."""
    scheme = IdScheme(scheme)
    if scheme is IdScheme.RAW:
        return None
    return class_ids(graph, rng, mentioned(graph, *words) if scheme is IdScheme.MENTION else (), classes)


def scheme_of(manifest: dict) -> IdScheme:
    """The id scheme a checkpoint was trained with (RAW for checkpoints from before schemes)."""
    return IdScheme(manifest.get("ids") or manifest.get("config", {}).get("ids") or IdScheme.RAW.value)


def renamed(example, ids: IdMap):
    """`example` (a `planner.training.examples.Example`) read through `ids`: graph, words, feedback, draft, target, goal."""
    f = ids.forward
    return replace(
        example, graph=ids.graph(example.graph), description=ids.text(example.description), title=ids.text(example.title),
        target=ids.lines(example.target), feedback=ids.lines(example.feedback),
        draft=None if example.draft is None else ids.lines(example.draft),
        goal=tuple((r, f[int(n)], t if r == "STATE" else f[int(t)]) for r, n, t in example.goal),
    )  # fmt: skip
