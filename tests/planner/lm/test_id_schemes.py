"""Id schemes: relabelling, class ids, the class table a checkpoint records, mention ids."""

import re

import numpy as np

from embodied.state.symbolic import SymbolicState
from planner.lm.id_schemes import ID_CLASSES, LABELS, PER_CLASS, IdScheme, class_ids, classes_of, mentioned, model_ids
from planner.lm.tokenizer import NUMBER_TOKENS
from planner.training.examples import relabel
from tests.support.kitchen import IDS
from tests.support.tiny_lm import GRAPH, tiny_example


def test_relabelling_renames_ids_consistently():
    rng = np.random.default_rng(0)
    ex = relabel(tiny_example(feedback=(f"[OPEN] <kitchencabinet> ({IDS['cabinet']}) failed.",)), rng)
    names = {int(n["id"]): n["class_name"] for n in ex.graph["nodes"]}
    assert set(names) != {int(n["id"]) for n in GRAPH["nodes"]} and max(names) < NUMBER_TOKENS
    for line in (*ex.target, *ex.feedback):
        for name, ident in re.findall(r"<(\w+)> \((\d+)\)", line):
            assert names[int(ident)] == name  # every id still names an object of the class written
    state = SymbolicState.from_graph(ex.graph)
    assert len(state.edges) == len(SymbolicState.from_graph(GRAPH).edges)


def test_class_ids_are_a_bijection_that_names_classes_the_same_in_every_scene():
    shifted = {**GRAPH, "nodes": [{**n, "id": int(n["id"]) + 500} for n in GRAPH["nodes"]],
               "edges": [{**e, "from_id": int(e["from_id"]) + 500, "to_id": int(e["to_id"]) + 500} for e in GRAPH["edges"]],
               "robot_id": int(GRAPH["robot_id"]) + 500}  # the same house under other ids  # fmt: skip
    a, b = class_ids(GRAPH), class_ids(shifted)
    assert sorted(a.forward) == sorted(int(n["id"]) for n in GRAPH["nodes"])
    assert len(set(a.forward.values())) == len(a.forward) and max(a.forward.values()) < NUMBER_TOKENS
    assert a.forward[IDS["fridge"]] == b.forward[IDS["fridge"] + 500]  # a class's first object: one token in every house
    line = f"[PUTIN] <milk> ({IDS['milk']}) <fridge> ({IDS['fridge']})"
    assert a.back(a.text(line)) == line and a.text(line) != line
    shuffled = {class_ids(GRAPH, np.random.default_rng(s)).forward[IDS["fridge"]] for s in range(5)}
    assert shuffled == {a.forward[IDS["fridge"]]}  # one fridge: shuffling ranks cannot move it


def test_every_class_a_scene_can_hold_has_an_id_block_below_the_single_tokens():
    from embodied.scene.catalog import FIXTURE_CLASSES, PROP_CLASSES
    from embodied.scene.spec import ROOM_CLASSES

    missing = {*FIXTURE_CLASSES, *PROP_CLASSES, *ROOM_CLASSES, "floor", "door", "character"} - set(ID_CLASSES)
    assert not missing, f"append {sorted(missing)} to planner.lm.id_schemes.ID_CLASSES (never insert: trained models know the blocks)"
    assert len(set(ID_CLASSES)) == len(ID_CLASSES) and 1 + len(ID_CLASSES) * PER_CLASS <= LABELS


def test_a_checkpoint_reads_ids_through_the_class_table_it_records():
    table = tuple(reversed(ID_CLASSES))
    ours, theirs = class_ids(GRAPH), class_ids(GRAPH, classes=classes_of({"id_classes": list(table)}))
    assert ours.forward[IDS["fridge"]] != theirs.forward[IDS["fridge"]]
    assert classes_of({}) == ID_CLASSES  # checkpoints from before the table was recorded: the order they were trained with


def _with_second_cup_in_second_cabinet(graph: dict) -> tuple[dict, int, int]:
    """`graph` plus a cup inside a second kitchen cabinet, both with ids above every other node's."""
    cup, cabinet = 900, 901
    nodes = {n["class_name"]: n for n in graph["nodes"]}
    extra = [{**nodes["cup"], "id": cup}, {**nodes["kitchencabinet"], "id": cabinet}]
    edges = [{"from_id": cup, "to_id": cabinet, "relation_type": "INSIDE"},
             {"from_id": cup, "to_id": IDS["room"], "relation_type": "INSIDE"},  # after its host: the room is no host
             {"from_id": cabinet, "to_id": IDS["room"], "relation_type": "INSIDE"}]  # fmt: skip
    return {**graph, "nodes": [*graph["nodes"], *extra], "edges": [*graph["edges"], *edges]}, cup, cabinet


def test_mention_ids_rank_the_named_object_and_its_host_first_in_their_class():
    graph, cup, cabinet = _with_second_cup_in_second_cabinet(GRAPH)
    words = ("Tidy up", f"Put the cup ({cup}) on the table.")
    assert mentioned(graph, *words) == (cup, cabinet)  # the named cup, then what it is inside
    by_class = class_ids(graph)  # id order: the other cup and cabinet come first
    for rng in (None, *(np.random.default_rng(s) for s in range(4))):
        ids = model_ids(IdScheme.MENTION, graph, rng, words)
        assert ids.forward[cup] == by_class.forward[IDS["cup"]] and ids.forward[cabinet] == by_class.forward[IDS["cabinet"]]
        assert sorted(ids.forward.values()) == sorted(by_class.forward.values())  # the same ids, only the ranks moved
    line = f"[GRAB] <cup> ({cup})"
    assert ids.back(ids.text(line)) == line
    assert model_ids(IdScheme.MENTION, graph, None, ("no ids here",)).forward == by_class.forward
    assert model_ids(IdScheme.RAW, graph) is None
