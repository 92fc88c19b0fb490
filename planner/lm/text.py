"""The language-model planner's text: a prompt after the paper's, built from the scene graph a planner sees.

The paper's lists each room's objects by id and name only; this one adds their states and the host
each is on or in (BENCHMARKS.md's fidelity table says why), and keeps the last `history` feedback
sentences without the plans they were about.

    Write the plan as script lines, one action per line, and end with END. Actions: [WALK] [GRAB] ...
    Task: Store the leftovers
    Description: Put the chicken in the fridge and close it.
    The robot is in kitchen 3 and holds nothing.
    kitchen 3:
    30 fridge [CLOSED]
    123 chicken in 30
    ...
    Feedback from past executions:
    Null
    The draft plan:
    Null

and the target, the plan's script lines and then `END`. Per room, one line per object (`id name`,
its states, and the host it is on or in), hosts first and their contents right after them, so the
lines a plan needs sit together. The prefix up to `The draft plan:` is the same for every inner
iteration of one outer round (`prompt_parts`), which is what lets the decoder keep its key-value
cache across iterations. Nothing here imports torch or MuJoCo.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from embodied.execution.outcome import PlanEnd
from embodied.scene.spec import PLACEMENTS, Relation
from planner.lm.plan_tracking import claimed_states
from skills.results import FailureKind
from skills.verbs import PHYSICAL_VERBS

END = "END"
NULL = "Null"
FEEDBACK_HEADER = "Feedback from past executions:"
DRAFT_HEADER = "The draft plan:"
INSTRUCTION = (
    "Write the plan as script lines, one action per line, and end with END. Actions: " + " ".join(f"[{v}]" for v in PHYSICAL_VERBS) + "."
)
LISTED_KINDS = ("fixture", "door", "prop", "floor")  # what a room lists (not the robot, not rooms themselves)


@dataclass(frozen=True)
class SceneObject:
    id: int
    name: str
    kind: str
    states: tuple[str, ...]
    host: tuple[str, int] | None  # ("on" | "in", host id)

    def line(self) -> str:
        states = "".join(f" [{s}]" for s in self.states)
        where = f" {self.host[0]} {self.host[1]}" if self.host else ""
        return f"{self.id} {self.name}{states}{where}"


def scene_objects(graph: dict) -> dict[int, list[SceneObject]]:
    """room id -> the objects in it (hosts first, each followed by what is on or in it)."""
    nodes = {int(n["id"]): n for n in graph["nodes"]}
    rooms = {i for i, n in nodes.items() if n.get("kind") == "room"}
    room_of: dict[int, int] = {}
    host_of: dict[int, tuple[str, int]] = {}
    for e in graph["edges"]:
        src, dst, rel = int(e["from_id"]), int(e["to_id"]), e["relation_type"]
        if rel == Relation.INSIDE and dst in rooms:
            room_of.setdefault(src, dst)
        elif rel in PLACEMENTS and src in nodes and dst in nodes:
            host_of[src] = ("on" if rel == Relation.ON else "in", dst)
    objects = {
        i: SceneObject(i, n["class_name"], n["kind"], tuple(sorted(n.get("states", ()))), host_of.get(i))
        for i, n in nodes.items()
        if n.get("kind") in LISTED_KINDS
    }
    contents: dict[int, list[int]] = defaultdict(list)
    for i, o in objects.items():
        if o.host and o.host[1] in objects:
            contents[o.host[1]].append(i)
    by_room: dict[int, list[SceneObject]] = {r: [] for r in sorted(rooms)}
    placed: set[int] = set()

    def add(i: int, room: int) -> None:
        if i in placed:
            return
        placed.add(i)
        by_room[room].append(objects[i])
        for child in sorted(contents.get(i, ())):
            add(child, room)

    for i in sorted(objects):
        o = objects[i]
        room = room_of.get(i)
        if room is None or (o.host and o.host[1] in objects):
            continue  # listed under its host (or, outside every room, not at all)
        add(i, room)
    for i in sorted(set(objects) - placed):  # on or in a host that is in no room: listed in its own room
        if room_of.get(i) is not None:
            by_room[room_of[i]].append(objects[i])
    return by_room


def robot_line(graph: dict) -> str:
    nodes = {int(n["id"]): n for n in graph["nodes"]}
    robot = int(graph["robot_id"])
    room = next((int(e["to_id"]) for e in graph["edges"] if int(e["from_id"]) == robot and e["relation_type"] == Relation.INSIDE), None)
    held = [int(e["to_id"]) for e in graph["edges"] if int(e["from_id"]) == robot and e["relation_type"] == Relation.HOLDS]
    where = f"{nodes[room]['class_name']} {room}" if room is not None else "no room"
    holds = ", ".join(f"{i} {nodes[i]['class_name']}" for i in held) or "nothing"
    return f"The robot is in {where} and holds {holds}."


def scene_text(graph: dict) -> str:
    """The robot's line, then per room a header and one line per object."""
    nodes = {int(n["id"]): n for n in graph["nodes"]}
    lines = [robot_line(graph)]
    for room, objects in scene_objects(graph).items():
        lines.append(f"{nodes[room]['class_name']} {room}:")
        lines += [o.line() for o in objects]
    return "\n".join(lines)


def prompt_parts(title: str, description: str, graph: dict, feedback: tuple[str, ...] | list[str], history: int) -> tuple[str, str]:
    """(prefix, draft header): the text before the draft, which is fixed within an outer round, and
    the header the draft follows. Only the last `history` feedback sentences are kept."""
    kept = list(feedback)[-history:] if history > 0 else []
    head = [INSTRUCTION, f"Task: {title}", f"Description: {description}", scene_text(graph), FEEDBACK_HEADER, *(kept or [NULL])]
    return "\n".join(head) + "\n", DRAFT_HEADER + "\n"


def draft_text(draft: list[str] | tuple[str, ...] | None) -> str:
    """The draft block: its lines, or `Null` for the first draft; always ends with a newline."""
    return ("\n".join(draft) if draft else NULL) + "\n"


def prompt_text(title: str, description: str, graph: dict, feedback=(), history: int = 3, draft=None) -> str:
    prefix, header = prompt_parts(title, description, graph, feedback, history)
    return prefix + header + draft_text(draft)


WORLD_MODEL_INSTRUCTION = "Say what executing the plan gives: the kind of its outcome, then the executor's sentence, and end with END."
PLAN_HEADER = "The plan:"
OUTCOME_HEADER = "The outcome:"


STEP_WORLD_MODEL_INSTRUCTION = (
    "After each step of the plan say ok, or the kind of its failure and the executor's sentence; after the last, the outcome; end with END."
)
STEP_OK = "ok"  # a step world model's verdict on a step that runs


def world_model_prompt(title: str, description: str, graph: dict, plan: list[str] | tuple[str, ...]) -> str:
    """The world model reads the task, the scene (states and hosts) and a plan; it writes the
    outcome's kind on one line and the executor's sentence on the next (`target_text`)."""
    parts = [WORLD_MODEL_INSTRUCTION, f"Task: {title}", f"Description: {description}", scene_text(graph), PLAN_HEADER]
    return "\n".join([*parts, *(plan or [NULL]), OUTCOME_HEADER]) + "\n"


def canonical_kind(written: str) -> str:
    """A kind as the model writes it (lower case) -> as the executor names it (`PRECONDITION`,
    `goal_unmet`, `success`); a word that names no kind is kept as written."""
    if written in (PlanEnd.SUCCESS, PlanEnd.GOAL_UNMET):
        return written
    return written.upper() if written.upper() in FailureKind.__members__ else written


def written_outcome(lines: list[str]) -> tuple[str, str | None]:
    """(kind as the executor names it, sentence | None) of a world model's answer lines (`script_lines`
    of what it wrote): the kind on the first line, the sentence on the next; no lines, or `success`,
    is a predicted success, and a failure without a sentence is worded by its kind line alone."""
    if not lines:
        return PlanEnd.SUCCESS, None
    kind = canonical_kind(lines[0].strip().lower())
    return kind, None if kind == PlanEnd.SUCCESS else (lines[1] if len(lines) > 1 else lines[0])


def step_world_model_segments(title: str, description: str, graph: dict, plan: list[str] | tuple[str, ...],
                              verdicts: list[str] | tuple[str, ...], tracked: bool = False) -> list[tuple[str, bool]]:  # fmt: skip
    """A step world model's text as (text, written by the model) segments: the task and scene, then
    each step of `plan` followed by its verdict line (`ok`, or the failure's kind and sentence and
    END, which ends the text), and after the last step `The outcome:` and the outcome's lines.
    `verdicts` are the lines the model writes: the leading `ok`s, then the kind and sentence.
    `tracked`: after each `ok`, the robot's place and hand as the plan claims them (read, not
    written; `planner.lm.plan_tracking`)."""
    parts = [STEP_WORLD_MODEL_INSTRUCTION, f"Task: {title}", f"Description: {description}", scene_text(graph), PLAN_HEADER]
    segments = [("\n".join(parts) + "\n", False)]
    runs = next((i for i, v in enumerate(verdicts) if v != STEP_OK), len(verdicts))
    states = claimed_states(plan) if tracked else []
    for i, line in enumerate(plan[: runs + 1]):
        segments.append((line + "\n", False))
        if i < runs:
            segments.append((STEP_OK + "\n", True))
            if tracked:
                segments.append((states[i] + "\n", False))
    if runs >= len(plan):
        segments.append((OUTCOME_HEADER + "\n", False))
    segments.append((target_text(verdicts[runs:]), True))
    return segments


def script_lines(lines: Iterable[str]) -> tuple[list[str], bool]:
    """(script lines, ended) of a model's answer, one place for every reader of answers: each line
    stripped, blank lines and code fences (```) dropped, cut before an `END` line (ended: there was one)."""
    kept = [x.strip() for x in lines if x.strip() and not x.strip().startswith("```")]
    return (kept[: kept.index(END)], True) if END in kept else (kept, False)


def lines_text(lines: Sequence[str]) -> str:
    """Script lines as the model writes them, each ended by a newline."""
    return "".join(f"{line}\n" for line in lines)


def target_text(plan: list[str] | tuple[str, ...]) -> str:
    """What the model writes after the prompt: the plan's lines, then END."""
    return lines_text(plan) + END
