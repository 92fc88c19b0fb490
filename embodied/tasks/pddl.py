"""Expert plans from a classical planner: the symbolic domain exported as PDDL, solved by pyperplan.

`DOMAIN` is the STRIPS version of the symbolic executor's semantics (one hand, closed containers
block their interior, an appliance that is on cannot be opened and an open one cannot be switched
on). `problem_pddl` writes one task over its relevant objects (the goal's nodes, what they stand
on or are in, and any tools), and `expert_plan` solves it with A* and the FF heuristic and turns
the operators back into typed actions. The plan is only returned after the symbolic executor has
replayed it from the full initial state and every step succeeded and every goal condition holds.

Walking targets the object acted on (or, for a container, the container), never a room: the
physical navigation plans paths between rooms by itself.
"""

from __future__ import annotations

import logging
import tempfile
import zlib
from pathlib import Path

from embodied.execution.symbolic import SymbolicExecutor
from embodied.scene.spec import PLACEMENTS, Relation
from embodied.state.goals import GoalCondition
from embodied.state.symbolic import SymbolicState
from skills.actions import Action

DOMAIN = """(define (domain household)
  (:requirements :strips)
  (:predicates (at ?x) (handfree) (holding ?x) (on ?x ?y) (inside ?x ?y)
               (grabbable ?x) (surface ?x) (container ?x) (accessible ?x)
               (openable ?x) (isopen ?x) (isclosed ?x) (switchable ?x) (ison ?x) (isoff ?x)
               (clean ?x) (dirty ?x) (loose ?x))
  (:action walk :parameters (?from ?to)
    :precondition (at ?from) :effect (and (at ?to) (not (at ?from))))
  (:action grab-from-surface :parameters (?o ?s)
    :precondition (and (at ?o) (handfree) (grabbable ?o) (on ?o ?s))
    :effect (and (holding ?o) (not (handfree)) (not (on ?o ?s))))
  (:action grab-from-container :parameters (?o ?c)
    :precondition (and (at ?c) (handfree) (grabbable ?o) (inside ?o ?c) (accessible ?c))
    :effect (and (holding ?o) (not (handfree)) (not (inside ?o ?c))))
  (:action grab-loose :parameters (?o)
    :precondition (and (at ?o) (handfree) (grabbable ?o) (loose ?o))
    :effect (and (holding ?o) (not (handfree)) (not (loose ?o))))
  (:action putback :parameters (?o ?s)
    :precondition (and (holding ?o) (at ?s) (surface ?s))
    :effect (and (on ?o ?s) (handfree) (not (holding ?o))))
  (:action putin :parameters (?o ?c)
    :precondition (and (holding ?o) (at ?c) (container ?c) (accessible ?c))
    :effect (and (inside ?o ?c) (handfree) (not (holding ?o))))
  (:action open :parameters (?c)
    :precondition (and (at ?c) (handfree) (openable ?c) (isclosed ?c) (isoff ?c))
    :effect (and (isopen ?c) (accessible ?c) (not (isclosed ?c))))
  (:action close :parameters (?c)
    :precondition (and (at ?c) (handfree) (openable ?c) (isopen ?c))
    :effect (and (isclosed ?c) (not (isopen ?c)) (not (accessible ?c))))
  (:action switchon :parameters (?o)
    :precondition (and (at ?o) (handfree) (switchable ?o) (isoff ?o) (isclosed ?o))
    :effect (and (ison ?o) (not (isoff ?o))))
  (:action switchoff :parameters (?o)
    :precondition (and (at ?o) (handfree) (switchable ?o) (ison ?o))
    :effect (and (isoff ?o) (not (ison ?o))))
  (:action wipe :parameters (?s ?tool)
    :precondition (and (holding ?tool) (at ?s) (surface ?s))
    :effect (and (clean ?s) (not (dirty ?s))))
  (:action wash :parameters (?o)
    :precondition (and (holding ?o))
    :effect (and (clean ?o) (not (dirty ?o)))))
"""
_GOAL_STATE = {"OPEN": "isopen", "CLOSED": "isclosed", "ON": "ison", "OFF": "isoff", "CLEAN": "clean", "DIRTY": "dirty"}
_VERB = {"walk": "WALK", "grab-from-surface": "GRAB", "grab-from-container": "GRAB", "grab-loose": "GRAB",
         "putback": "PUTBACK", "putin": "PUTIN",
         "open": "OPEN", "close": "CLOSE", "switchon": "SWITCHON", "switchoff": "SWITCHOFF", "wipe": "WIPE", "wash": "WASH"}  # fmt: skip
EXPERT_VERBS = frozenset(_VERB.values())  # the verbs an expert plan is written in


class NoPlanError(RuntimeError):
    """The planner found no plan, or its plan did not replay in the symbolic executor."""


def relevant_objects(state: SymbolicState, goal: tuple[GoalCondition, ...], tools: tuple[int, ...] = ()) -> list[int]:
    """Goal nodes and tools, plus everything they stand on or are inside (floors too, rooms not)."""
    seeds = {g.node for g in goal if g.relation != Relation.HOLDS} | {int(g.target) for g in goal if g.relation != "STATE"} | set(tools)
    out, frontier = set(seeds), list(seeds)
    while frontier:
        n = frontier.pop()
        for r in PLACEMENTS:
            for h in state.targets(n, r):
                if h not in out and state.nodes[h].kind != "room":
                    out.add(h)
                    frontier.append(h)
    return sorted(out)


def problem_pddl(state: SymbolicState, goal: tuple[GoalCondition, ...], objects: list[int]) -> str:
    name = lambda n: f"o{n}"  # noqa: E731
    init = ["(at start)"] if not state.held() else [f"(at {name(state.held()[0])})"]
    init.append("(handfree)" if not state.held() else f"(holding {name(state.held()[0])})")
    keep = set(objects)
    for n in objects:
        node = state.nodes[n]
        p, s = node.properties, node.states
        init += [f"({pred} {name(n)})" for prop, pred in (("GRABBABLE", "grabbable"), ("SURFACES", "surface"), ("CONTAINERS", "container"),
                 ("CAN_OPEN", "openable"), ("HAS_SWITCH", "switchable")) if prop in p]  # fmt: skip
        if "CONTAINERS" in p and ("CAN_OPEN" not in p or "OPEN" in s):
            init.append(f"(accessible {name(n)})")
        openable = "CAN_OPEN" in p and node.kind != "prop"
        init.append(f"(isopen {name(n)})" if openable and "OPEN" in s else f"(isclosed {name(n)})")
        init.append(f"(ison {name(n)})" if "HAS_SWITCH" in p and "ON" in s else f"(isoff {name(n)})")
        init += [f"({_GOAL_STATE[x]} {name(n)})" for x in ("CLEAN", "DIRTY") if x in s]
        hosts = [(r, h) for r in PLACEMENTS for h in state.targets(n, r) if state.nodes[h].kind != "room"]
        init += [f"({r.lower()} {name(n)} {name(h)})" for r, h in hosts if h in keep]
        if node.kind == "prop" and not hosts and n not in state.held():  # fallen over, resting on nothing known
            init.append(f"(loose {name(n)})")
    goals = []
    for g in goal:
        if g.relation == "STATE":
            goals.append(f"({_GOAL_STATE[str(g.target)]} {name(g.node)})")
        elif g.relation == Relation.HOLDS:
            goals.append(f"(holding {name(int(g.target))})")
        else:
            goals.append(f"({g.relation.lower()} {name(g.node)} {name(int(g.target))})")
    objs = " ".join(["start", *(name(n) for n in objects)])
    return (f"(define (problem task) (:domain household)\n  (:objects {objs})\n  (:init {' '.join(sorted(set(init)))})\n"
            f"  (:goal (and {' '.join(goals)})))\n")  # fmt: skip


def solve_pddl(domain: str, problem: str) -> list[tuple[str, ...]] | None:
    """Operators of a plan, each as (name, arg, ...), or None when the problem has no plan."""
    from pyperplan.heuristics.relaxation import hFFHeuristic
    from pyperplan.planner import _ground, _parse
    from pyperplan.search import astar_search

    logging.getLogger().setLevel(max(logging.getLogger().level, logging.WARNING))
    with tempfile.TemporaryDirectory() as tmp:
        d, p = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        d.write_text(domain)
        p.write_text(problem)
        task = _with_stable_hashes(_ground(_parse(str(d), str(p))))
    solution = astar_search(task, hFFHeuristic(task))
    if solution is None:
        return None
    return [tuple(op.name.strip("()").split()) for op in solution]


class _Fact(str):
    """A ground fact whose hash does not depend on PYTHONHASHSEED. pyperplan keeps facts in sets
    and iterates over them, so with str's salted hash two processes can find different plans."""

    __slots__ = ()

    def __hash__(self) -> int:
        return zlib.crc32(self.encode())


def _with_stable_hashes(task):
    """The grounded pyperplan task with every fact a `_Fact` and operators in name order, so the
    search (and the plan it returns) is the same in every process."""
    facts = {f: _Fact(f) for f in task.facts}

    def conv(xs):
        return frozenset(facts[x] for x in xs)

    task.facts, task.initial_state, task.goals = conv(task.facts), conv(task.initial_state), conv(task.goals)
    for op in task.operators:
        op.preconditions, op.add_effects, op.del_effects = conv(op.preconditions), conv(op.add_effects), conv(op.del_effects)
    task.operators.sort(key=lambda op: op.name)
    return task


def to_actions(ops: list[tuple[str, ...]], state: SymbolicState) -> list[Action]:
    node = lambda s: int(s[1:])  # noqa: E731
    out = []
    for op in ops:
        verb = _VERB[op[0]]
        if op[0] == "walk":
            args = (node(op[2]),)
        elif op[0].startswith("grab") or op[0] == "wipe":
            args = (node(op[1]),)
        else:
            args = tuple(node(a) for a in op[1:])
        out.append(Action(verb, args, tuple(state.nodes[a].class_name for a in args)))
    return out


def expert_plan(state: SymbolicState, goal: tuple[GoalCondition, ...], tools: tuple[int, ...] = ()) -> list[Action]:
    """A validated plan from `state` to `goal` (raises `NoPlanError`)."""
    if all(g.holds(state) for g in goal):
        return []
    objects = relevant_objects(state, goal, tools)
    ops = solve_pddl(DOMAIN, problem_pddl(state, goal, objects))
    if ops is None:
        raise NoPlanError("the classical planner found no plan")
    actions = to_actions(ops, state)
    replay = SymbolicExecutor(state)
    for a in actions:
        r = replay.execute(a)
        if not r.success:
            raise NoPlanError(f"the plan does not replay symbolically: {r.message}")
    missing = [g for g in goal if not g.holds(replay.state)]
    if missing:
        raise NoPlanError(f"the plan leaves {len(missing)} goal condition(s) unmet")
    return actions
