"""Words for curriculum goals: a small phrase grammar over goal atoms.

Each atom (`Clause`: what kind, which props, which host or device, as the task text names them)
has many phrasings: verbs and synonyms ("put", "place", "stow", "switch on", "turn ... on"),
imperatives and statements ("the mug goes in the sink"), two props to one host as "the a and the
b" or "both the a and the b", and a CLOSE right after a placement into the same host as "and close
it". Clauses are joined in several ways ("X and Y", "X, then Y", "First X, then Y, and finally Z",
sentences of their own). Titles are generic ("A few chores") or the first clause. Nothing here
knows a template: `embodied.tasks.curriculum` refuses wordings that match a held-out one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from embodied.tasks.query import PLURAL_NAMES

# {x}: the props ("the mug", "the mug and the cup"); {h}: the host or device ("the fridge"); {s}/{v}: agreement
PHRASES: dict[str, tuple[str, ...]] = {
    "put_in": ("put {x} in {h}", "place {x} inside {h}", "store {x} in {h}", "move {x} into {h}", "stow {x} in {h}",
               "drop {x} into {h}", "get {x} into {h}", "{x} {goes} in {h}", "{x} should end up inside {h}", "tuck {x} into {h}"),
    "put_on": ("put {x} on {h}", "set {x} on {h}", "place {x} onto {h}", "leave {x} on {h}", "bring {x} over to {h}",
               "move {x} onto {h}", "{x} {belongs} on {h}", "lay {x} on {h}", "{x} should be on {h}"),
    "switch_on": ("switch on {h}", "turn on {h}", "turn {h} on", "switch {h} on", "power up {h}", "start {h}", "{h} should be on"),
    "switch_off": ("switch off {h}", "turn off {h}", "turn {h} off", "shut off {h}", "power down {h}", "{h} should be off"),
    "open": ("open {h}", "leave {h} open", "pull {h} open", "make sure {h} is open", "open up {h}"),
    "close": ("close {h}", "shut {h}", "make sure {h} is closed", "leave {h} closed", "push {h} shut"),
    "close_it": ("close it", "shut it", "close it afterwards", "shut it after that", "leave it closed"),
    "wash": ("wash {x}", "clean {x}", "rinse {x} clean", "give {x} a wash", "{x} {needs} washing", "scrub {x}"),
    "wipe": ("wipe {h}", "wipe down {h}", "clean {h}", "wipe {h} clean", "{h} needs wiping", "give {h} a wipe"),
}  # fmt: skip
JOINS_TWO = ("{0} and {1}", "{0}, then {1}", "{0}. {1}", "{0}; {1}", "{0}, and {1}")
JOINS_MANY = ("{head} and {last}", "{head}, then {last}", "First {first}, then {middle}, and finally {last}", "{sentences}")
TITLES = ("A few chores", "Some things to do", "Help around the house", "Household jobs", "A short to-do list", "Errands at home",
          "Chores", "Quick jobs", "Tasks for the robot", "Around the house")  # fmt: skip


@dataclass(frozen=True)
class Clause:
    """One goal atom to word: its kind (an `AtomKind` value), the props it moves or washes, the
    host or device it is about, and whether it refers back to the clause before ("close it")."""

    kind: str
    props: tuple[str, ...]
    host: str
    anaphoric: bool = False


def phrase_bank_size() -> int:
    """Phrasings of atoms, joins and titles together."""
    return sum(len(v) for v in PHRASES.values()) + len(JOINS_TWO) + len(JOINS_MANY) + len(TITLES)


def _pick(options: tuple[str, ...], rng: np.random.Generator) -> str:
    return options[int(rng.integers(len(options)))]


def _props(names: tuple[str, ...], rng: np.random.Generator) -> str:
    if len(names) == 1:
        return f"the {names[0]}"
    both = "both " if rng.random() < 0.4 else ""
    return f"{both}the {names[0]} and the {names[1]}"


def word(c: Clause, rng: np.random.Generator) -> str:
    """One clause in words, lower case."""
    if c.anaphoric:
        return _pick(PHRASES["close_it"], rng)
    plural = len(c.props) > 1 or any(p in PLURAL_NAMES for p in c.props)
    text = _pick(PHRASES[str(c.kind)], rng)
    return text.format(x=_props(c.props, rng) if c.props else "", h=f"the {c.host}", goes="go" if plural else "goes",
                       belongs="belong" if plural else "belongs", needs="need" if plural else "needs")  # fmt: skip


def _units(clauses: list[Clause], rng: np.random.Generator) -> list[str]:
    """The clauses in words, an anaphoric one joined to the clause it refers to."""
    units: list[str] = []
    for c in clauses:
        if c.anaphoric and units:
            units[-1] += f" and {word(c, rng)}"
        else:
            units.append(word(c, rng))
    return units


def _capitalised(text: str) -> str:
    return text[:1].upper() + text[1:]


def describe(clauses: list[Clause], rng: np.random.Generator) -> str:
    """The task description: the clauses in words, joined into one or more sentences."""
    units = _units(clauses, rng)
    if len(units) == 1:
        text = units[0]
    elif len(units) == 2:
        text = _pick(JOINS_TWO, rng).format(*units)
    else:
        join = _pick(JOINS_MANY, rng)
        text = join.format(head=", ".join(units[:-1]), last=units[-1], first=units[0], middle=", ".join(units[1:-1]),
                           sentences=". ".join(_capitalised(u) for u in units))  # fmt: skip
    return ". ".join(_capitalised(s.strip()) for s in text.split(". ")) + "."


def title_of(clauses: list[Clause], rng: np.random.Generator) -> str:
    """A generic title, or the first clause's words."""
    if rng.random() < 0.5:
        return _pick(TITLES, rng)
    return _capitalised(_units(clauses[:2] if len(clauses) > 1 and clauses[1].anaphoric else clauses[:1], rng)[0])
