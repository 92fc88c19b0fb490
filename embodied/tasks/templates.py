"""The task templates: each picks objects in a scene and states a goal, with varied wording.

A template's `sample(query)` returns a `TaskDraft` (goal, initial-state edits, tools the expert
may use, and the words that fill its titles and descriptions) or None when the scene lacks what
it needs. `TEMPLATES` is the registry; add an entry and the dataset builder, the split logic and
the tests pick it up. Goals only use relations the physical world can make true.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from embodied.scene.catalog import PROP_CLASSES
from embodied.scene.spec import Relation
from embodied.state.goals import GoalCondition
from embodied.tasks.query import SceneQuery
from embodied.tasks.spec import StateEdit

DISHES = ("cup", "mug", "waterglass", "wineglass", "plate", "dishbowl")
SNACKS = ("chips", "candybar", "crackers", "cupcake", "apple", "bananas")
TOILETRIES = ("toothbrush", "toothpaste", "barsoap", "hairproduct", "facecream")
LIVING_THINGS = ("book", "remotecontrol", "cellphone")
DEVICES = ("tv", "tablelamp", "computer", "coffeemaker", "toaster")


@dataclass(frozen=True)
class TaskDraft:
    goal: tuple[GoalCondition, ...]
    words: dict[str, str]
    edits: tuple[StateEdit, ...] = ()
    tools: tuple[int, ...] = ()


@dataclass(frozen=True)
class TaskTemplate:
    name: str
    titles: tuple[str, ...]
    descriptions: tuple[str, ...]
    sample: Callable[[SceneQuery], TaskDraft | None] = field(repr=False)


def on(a: int, b: int) -> GoalCondition:
    return GoalCondition(Relation.ON, a, b)


def inside(a: int, b: int) -> GoalCondition:
    return GoalCondition(Relation.INSIDE, a, b)


def state(n: int, s: str) -> GoalCondition:
    return GoalCondition("STATE", n, s)


def movable_to(q: SceneQuery, classes, host: int, k: int = 1, avoid: frozenset[int] | set[int] = frozenset()) -> list[int] | None:
    """k props of these classes that may go to `host` and are not already there (nor in `avoid`);
    when the house has fewer, new ones are added elsewhere as initial-state edits."""
    have = [p for p in q.props(classes) if q.may_hold(p, host) and not q.is_on_or_in(p, host) and p not in avoid]
    fits = [c for c in classes if q.state.nodes[host].class_name in PROP_CLASSES[c].hosts]
    while len(have) < k and fits:
        new = q.spawn(fits, avoid=host)
        if new is None:
            break
        have.append(new)
    return q.pick(have, k)


def _one(q: SceneQuery, *classes: str) -> int | None:
    found = q.pick(q.of_class(*classes))
    return found[0] if found else None


def _into(classes, container: str, close: bool = False, k: int = 1, switch_on: bool = False):
    def sample(q: SceneQuery) -> TaskDraft | None:
        c = _one(q, container)
        items = movable_to(q, classes, c, k) if c is not None else None
        if not items:
            return None
        goal = tuple(inside(p, c) for p in items)
        edits: tuple[StateEdit, ...] = ()
        if close or switch_on:
            goal += (state(c, "CLOSED"),)
        if switch_on:
            goal += (state(c, "ON"),)
            edits = (StateEdit(c, "OFF"),)
        words = {"c": q.name(c), "a": q.name(items[0]), "b": q.name(items[-1]), "room": q.room_name(c)}
        return TaskDraft(goal, words, edits)

    return sample


def _onto(classes, surface: tuple[str, ...], k: int = 1):
    def sample(q: SceneQuery) -> TaskDraft | None:
        s = _one(q, *surface)
        items = movable_to(q, classes, s, k) if s is not None else None
        if not items:
            return None
        return TaskDraft(tuple(on(p, s) for p in items), {"s": q.name(s), "a": q.name(items[0]), "b": q.name(items[-1])})

    return sample


def _groceries(q: SceneQuery) -> TaskDraft | None:
    fridge, cabinet = _one(q, "fridge"), _one(q, "kitchencabinet")
    if fridge is None or cabinet is None:
        return None
    cold = movable_to(q, ("milk", "juice", "salmon", "chicken", "apple", "pear", "lime", "plum", "peach", "bellpepper"), fridge)
    dry = movable_to(q, ("cereal", "crackers", "chips", "candybar"), cabinet)
    if not cold or not dry:
        return None
    goal = (inside(cold[0], fridge), inside(dry[0], cabinet), state(fridge, "CLOSED"), state(cabinet, "CLOSED"))
    return TaskDraft(goal, {"a": q.name(cold[0]), "b": q.name(dry[0]), "f": q.name(fridge), "c": q.name(cabinet)})


def _appliance_task(device: str, item_classes, item_host: tuple[str, ...]):
    """Switch `device` on, with an item of `item_classes` on its host surface."""

    def sample(q: SceneQuery) -> TaskDraft | None:
        d = _one(q, device)
        if d is None:
            return None
        hosts = [h for h in q.hosts(d) if q.state.nodes[h].class_name in item_host] or q.of_class(*item_host)
        if not hosts:
            return None
        items = movable_to(q, item_classes, hosts[0])
        if not items:
            return None
        goal = (state(d, "ON"), on(items[0], hosts[0]))
        return TaskDraft(goal, {"d": q.name(d), "a": q.name(items[0]), "s": q.name(hosts[0])}, (StateEdit(d, "OFF"),))

    return sample


def _cook(q: SceneQuery) -> TaskDraft | None:
    stove = _one(q, "stove")
    pot = movable_to(q, ("cookingpot",), stove) if stove is not None else None
    if not pot:
        return None
    goal = (on(pot[0], stove), state(stove, "ON"))
    return TaskDraft(goal, {"a": q.name(pot[0])}, (StateEdit(stove, "OFF"), StateEdit(stove, "CLOSED")))


def _switch_many(on_: bool, k: int = 3):
    def sample(q: SceneQuery) -> TaskDraft | None:
        devices = q.pick(q.of_class(*DEVICES), k)
        if not devices:
            return None
        want, start = ("ON", "OFF") if on_ else ("OFF", "ON")
        goal = tuple(state(d, want) for d in devices)
        return TaskDraft(goal, {"a": q.name(devices[0]), "b": q.name(devices[1]), "c": q.name(devices[2])},
                         tuple(StateEdit(d, start) for d in devices))  # fmt: skip

    return sample


def _close_all(q: SceneQuery) -> TaskDraft | None:
    kitchen = [n for n in q.of_class("kitchencabinet", "fridge", "dishwasher", "microwave", "stove")]
    chosen = q.pick(kitchen, 3)
    if not chosen:
        return None
    edits = tuple(StateEdit(c, "OPEN") for c in chosen) + tuple(
        StateEdit(c, "OFF") for c in chosen if "HAS_SWITCH" in q.state.nodes[c].properties
    )
    return TaskDraft(tuple(state(c, "CLOSED") for c in chosen), {"room": q.room_name(chosen[0])}, edits)


def _movie_night(q: SceneQuery) -> TaskDraft | None:
    tv, table = _one(q, "tv"), _one(q, "coffeetable")
    snack = movable_to(q, SNACKS, table) if tv is not None and table is not None else None
    if not snack:
        return None
    return TaskDraft((state(tv, "ON"), on(snack[0], table)), {"a": q.name(snack[0])}, (StateEdit(tv, "OFF"),))


def _wipe(q: SceneQuery) -> TaskDraft | None:
    table = _one(q, "kitchentable", "kitchencounter", "coffeetable")
    sponge = _one(q, "washingsponge") or q.spawn(["washingsponge"])
    if table is None or sponge is None:
        return None
    sink = _one(q, "sink")
    goal = (state(table, "CLEAN"),) + ((inside(sponge, sink),) if sink is not None else ())
    words = {"s": q.name(table), "t": q.name(sponge), "k": q.name(sink) if sink is not None else "sink"}
    return TaskDraft(goal, words, (StateEdit(table, "DIRTY"),), tools=(sponge,))


def _wash_and_store(q: SceneQuery) -> TaskDraft | None:
    cabinet = _one(q, "kitchencabinet")
    dish = movable_to(q, DISHES, cabinet) if cabinet is not None else None
    if not dish:
        return None
    goal = (state(dish[0], "CLEAN"), inside(dish[0], cabinet), state(cabinet, "CLOSED"))
    return TaskDraft(goal, {"a": q.name(dish[0]), "c": q.name(cabinet)}, (StateEdit(dish[0], "DIRTY"),))


def _breakfast(q: SceneQuery) -> TaskDraft | None:
    groups = (("cereal", "crackers"), ("milk", "juice"), ("dishbowl", "plate"))
    # A table every group may go on: the kitchen table where the house has one, else the counter.
    tables = [t for t in q.of_class("kitchentable") or q.of_class("kitchencounter")
              if all(any(q.state.nodes[t].class_name in PROP_CLASSES[c].hosts for c in g) for g in groups)]  # fmt: skip
    table = q.pick(tables)[0] if tables else None
    if table is None:
        return None
    cereal = movable_to(q, ("cereal", "crackers"), table)
    drink = movable_to(q, ("milk", "juice"), table)
    bowl = movable_to(q, ("dishbowl", "plate"), table)
    if not cereal or not drink or not bowl:
        return None
    return TaskDraft((on(cereal[0], table), on(drink[0], table), on(bowl[0], table)),
                     {"a": q.name(cereal[0]), "b": q.name(drink[0]), "c": q.name(bowl[0]), "s": q.name(table)})  # fmt: skip


T = TaskTemplate
TEMPLATES: dict[str, TaskTemplate] = {t.name: t for t in [
    T("put_food_in_fridge", ("Put the {a} in the fridge", "Refrigerate the {a}", "Keep the {a} cold"),
      ("The {a} should go in the fridge.", "Find the {a} and put it inside the fridge.", "I want the {a} kept cold in the fridge."),
      _into(("apple", "pear", "lime", "plum", "peach", "bellpepper", "milk", "juice", "salmon", "chicken", "cupcake"), "fridge")),
    T("store_leftovers", ("Store the leftovers", "Put the {a} away in the fridge and shut it", "Save the {a} for later"),
      ("Put the leftover {a} in the fridge and close the fridge door.", "The {a} goes into the fridge; leave the fridge closed."),
      _into(("salmon", "chicken", "cupcake", "bananas", "apple"), "fridge", close=True)),
    T("put_away_groceries", ("Put the groceries away", "Unpack the groceries", "Stock the kitchen"),
      ("The {a} belongs in the {f} and the {b} in the {c}; close both afterwards.",
       "Put the {a} into the {f}, the {b} into the {c}, and shut them."), _groceries),
    T("set_the_table", ("Set the table", "Lay the table for dinner", "Get the table ready"),
      ("Put a {a} and a {b} on the {s}.", "Bring the {a} and the {b} to the {s} for dinner."),
      _onto(DISHES, ("kitchentable",), k=2)),
    T("clear_dishes_to_sink", ("Clear the dishes", "Take the dishes to the sink", "Tidy up after dinner"),
      ("Put the {a} and the {b} in the sink.", "The dirty {a} and {b} should end up in the sink."), _into(DISHES, "sink", k=2)),
    T("load_dishwasher", ("Load the dishwasher", "Put the dishes in the dishwasher", "Fill the dishwasher"),
      ("Put the {a} and the {b} inside the dishwasher and close it.", "Load the {a} and the {b} into the dishwasher; shut the door."),
      _into(DISHES, "dishwasher", close=True, k=2)),
    T("run_dishwasher", ("Run the dishwasher", "Wash the {a} in the dishwasher", "Start a dishwasher cycle"),
      ("Put the {a} in the dishwasher, close it and switch it on.", "Load the {a}, shut the dishwasher and turn it on."),
      _into(DISHES, "dishwasher", switch_on=True)),
    T("put_dishes_away", ("Put the dishes away", "Store the dishes", "Tidy the dishes into the cabinet"),
      ("Put the {a} and the {b} in the {c} and close it.", "The {a} and the {b} go into the {c}; shut it afterwards."),
      _into(DISHES, "kitchencabinet", close=True, k=2)),
    T("make_coffee", ("Make coffee", "Brew a coffee", "Start the coffee maker"),
      ("Switch on the {d} and put the {a} on the {s} next to it.", "Turn on the {d} and set the {a} by it on the {s}."),
      _appliance_task("coffeemaker", ("mug", "cup"), ("kitchencounter", "kitchencabinet"))),
    T("make_toast", ("Make toast", "Toast some bread", "Get the toaster going"),
      ("Turn on the {d} and put the {a} on the {s}.", "Switch the {d} on and have the {a} ready on the {s}."),
      _appliance_task("toaster", ("plate",), ("kitchencounter", "kitchencabinet"))),
    T("cook_on_stove", ("Cook something", "Put the pot on the stove", "Start cooking"),
      ("Put the {a} on the stove and switch the stove on.", "Place the {a} on the stove and turn it on."), _cook),
    T("switch_on_devices", ("Turn things on", "Switch on the {a}, the {b} and the {c}", "Power up the house"),
      ("Switch on the {a}, the {b} and the {c}.", "Turn on the {a}, then the {b}, then the {c}."), _switch_many(True)),
    T("switch_off_devices", ("Turn everything off", "Save electricity", "Switch off the {a}, the {b} and the {c}"),
      ("Switch off the {a}, the {b} and the {c}.", "Before leaving, turn off the {a}, the {b} and the {c}."), _switch_many(False)),
    T("close_kitchen_doors", ("Close the doors", "Shut all the cupboards", "Close everything in the {room}"),
      ("Several doors in the {room} were left open; close them.", "Shut the open doors and drawers in the {room}."), _close_all),
    T("movie_night", ("Movie night", "Get ready to watch TV", "Snack and a show"),
      ("Switch on the TV and put the {a} on the coffee table.", "Turn the TV on and bring the {a} to the coffee table."), _movie_night),
    T("tidy_living_room", ("Tidy the living room", "Clean up the living room", "Put things on the coffee table"),
      ("Put the {a} and the {b} on the {s}.", "Gather the {a} and the {b} onto the {s}."),
      _onto(LIVING_THINGS, ("coffeetable",), k=2)),
    T("shelve_things", ("Put things on the shelf", "Tidy up into the bookshelf", "Shelve the {a} and the {b}"),
      ("Put the {a} and the {b} in the {c}.", "The {a} and the {b} belong in the {c}."),
      _into(LIVING_THINGS, "bookshelf", k=2)),
    T("bedside_things", ("Get the bedside ready", "Bring things to the nightstand", "Prepare for bed"),
      ("Put the {a} and the {b} on the {s}.", "Take the {a} and the {b} to the {s} in the bedroom."),
      _onto(LIVING_THINGS, ("nightstand",), k=2)),
    T("do_laundry", ("Do the laundry", "Wash the towel", "Start the washing machine"),
      ("Put the {a} in the {c}, close it and switch it on.", "Load the {a} into the {c} and start it."),
      _into(("towel",), "washingmachine", switch_on=True)),
    T("tidy_bathroom", ("Tidy the bathroom", "Put the toiletries away", "Clear the bathroom counter"),
      ("Put the {a} and the {b} in the {c} and close it.", "Store the {a} and the {b} inside the {c}; shut its door."),
      _into(TOILETRIES, "bathroomcabinet", close=True, k=2)),
    T("wipe_surface", ("Wipe the {s}", "Clean the {s}", "The {s} is dirty"),
      ("Wipe the {s} with the {t} and put the {t} back in the {k}.",
       "Take the {t}, wipe the {s} clean, leave the {t} in the {k}."),
      _wipe),
    T("wash_and_store_dish", ("Wash the {a}", "Clean and put away the {a}", "Do a dish"),
      ("Wash the {a} and put it in the {c}, then close the cabinet.", "The {a} is dirty: wash it and store it in the {c}."),
      _wash_and_store),
    T("prepare_breakfast", ("Prepare breakfast", "Make breakfast", "Set out breakfast"),
      ("Put the {a}, the {b} and a {c} on the {s}.", "Breakfast: bring the {a}, the {b} and a {c} to the {s}."), _breakfast),
]}  # fmt: skip
