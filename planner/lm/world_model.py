"""The learned world model at inference: for a scene and a plan, the feedback the executor would give.

It is the planner's kind of model (a small Llama, its own tokenizer), reading the task, the scene
with states and hosts, and a plan. Three forms (`Role`): WORLD_MODEL reads the whole plan and writes
the outcome's kind (a `FailureKind`, `goal_unmet` or `success`) on one line and the executor's
sentence on the next (`text.world_model_prompt`); STEP_WORLD_MODEL writes a verdict after each step
(`ok`, or the failure's kind and sentence) and the outcome after the last
(`text.step_world_model_segments`), so that each step is judged where it is read, with the steps
before it and their verdicts in view, and every step of every plan is a label; TRACKED_STEP_WORLD_MODEL
also reads, after each `ok`, where the plan claims the robot is and what it holds
(`planner.lm.plan_tracking`). At inference a step world model reads the plan with `ok` after each
step in one forward pass and writes the outcome from the first step it would not pass, its
sentence opening on that step's line. `LearnedWorldModel` is what `--world-model DIR` loads;
`embodied bench world-model` scores it on held-out tasks. Its training is
`planner.training.world_model`.
"""

from __future__ import annotations

from pathlib import Path

from embodied.errors import UsageError
from embodied.execution.outcome import PlanEnd, fails_at_step
from embodied.script.actions import parse_action
from embodied.script.parser import ParseIssue
from planner.base import PlannerInput
from planner.lm.decoding import PrefixCache, decode
from planner.lm.id_schemes import classes_of, model_ids, scheme_of
from planner.lm.model import CheckpointKind, checkpoint_hash, load_checkpoint
from planner.lm.roles import Role
from planner.lm.text import STEP_OK, canonical_kind, step_world_model_segments, world_model_prompt, written_outcome
from skills.results import FailureKind

MAX_OUTCOME_TOKENS = 96


class LearnedWorldModel:
    """A trained world model, loaded from its checkpoint folder (`--world-model DIR`)."""

    name = "learned"

    def __init__(self, folder: Path, verdict_bar: float | None = None):
        """`verdict_bar`: a step world model fails the first step whose p(`ok`) is under it (None:
        the first whose likeliest verdict is not `ok`); `embodied bench world-model` shows the trade."""
        if verdict_bar is not None and not 0.0 < verdict_bar < 1.0:
            raise UsageError(f"a world model's verdict bar is a probability between 0 and 1 (exclusive), not {verdict_bar}")
        self.model, self.tok, self.manifest = load_checkpoint(Path(folder), kind=CheckpointKind.WORLD_MODEL)
        self.checkpoint_hash = checkpoint_hash(Path(folder))
        self.scheme, self.classes = scheme_of(self.manifest), classes_of(self.manifest)
        # Checkpoints from before step world models write the outcome after the whole plan.
        self.role = Role(self.manifest.get("role", Role.WORLD_MODEL.value))
        if verdict_bar is not None and not self.role.judges_steps:
            raise UsageError(f"--wm-bar needs a step world model; {folder} reads the whole plan (role {self.role.value})")
        self.verdict_bar = verdict_bar
        # The first token of each failure kind the model can write (none it was never taught), for `_verdict` under a bar.
        kinds = (k for k in FailureKind if k is not FailureKind.NONE)
        self.kind_openings = sorted({self.tok.encode(k.lower())[0] for k in kinds} - {self.tok.unk_id})

    def outcome(self, title: str, description: str, graph: dict, plan: list[str]) -> tuple[str, str | None]:
        """(kind, sentence | None) it predicts for `plan`; the kind as the executor names it, the
        sentence's ids the scene's."""
        kind, sentence, _ = self.outcome_with_ok(title, description, graph, plan)
        return kind, sentence

    def outcome_with_ok(self, title: str, description: str, graph: dict, plan: list[str]) -> tuple[str, str | None, list[float]]:
        """`outcome`, and from the same forward pass `ok_probabilities` (empty for a whole-plan world model)."""
        ids = model_ids(self.scheme, graph, words=(title, description), classes=self.classes)
        title, description, graph, plan = self._in_model_ids(ids, title, description, graph, plan)
        cache, failing, p_ok = self._judged_prefix(title, description, graph, plan)
        written = self._verdict(cache, failing is not None)
        if failing is not None:
            written = self._naming_the_step(cache, written, plan[failing])
        kind, sentence = written_outcome(self.tok.decode_lines(written)[0])  # a failure on one line is still a failure
        return kind, (ids.back(sentence) if ids is not None and sentence else sentence), p_ok

    @staticmethod
    def _in_model_ids(ids, title: str, description: str, graph: dict, plan: list[str]) -> tuple[str, str, dict, list[str]]:
        """The task, scene and plan as the model was trained to read them (`ids`: its id scheme's
        mapping of this scene, None where it reads the scene's own ids)."""
        if ids is None:
            return title, description, graph, plan
        return ids.text(title), ids.text(description), ids.graph(graph), list(ids.lines(plan))

    def _naming_the_step(self, cache: PrefixCache, written: list[int], line: str) -> list[int]:
        """`written` (a failure's kind, sentence, END) with the sentence opening on the step the
        verdicts judged failing, as the executor's sentences do (`<line> failed: ...`): left to
        itself the model may copy another step's line or a near id. The kind stays the model's; a
        line that does not parse keeps the model's sentence (the parser words those)."""
        newline = self.tok.newline_id
        if newline not in written or isinstance(parse_action(line), ParseIssue):
            return written
        kind = written[: written.index(newline) + 1]
        words = self.tok.decode_lines(kind)[0]
        if not words or not fails_at_step(canonical_kind(words[0].lower())):
            return written
        named = kind + self.tok.encode(f"{line} failed:")
        if written[: len(named)] == named:
            return written
        return named + decode(cache, named, self.tok, None, MAX_OUTCOME_TOKENS - len(named)).tokens

    def _judged_prefix(self, title: str, description: str, graph: dict, plan: list[str]) -> tuple[PrefixCache, int | None, list[float]]:
        """The cached tokens after which the model writes the outcome's kind and sentence, the
        index of the step it judges failing (None when it reads the whole plan) and p(`ok`) on each
        step. A step world model reads the plan with `ok` after every step in one forward pass; the
        first step after which it would not write `ok` is where it judges the plan to fail (greedy
        decoding would have stopped there too, since every earlier verdict it read is the one it
        would have written), and the cache is cut back to there."""
        if self.role is Role.WORLD_MODEL:
            prompt = world_model_prompt(title, description, graph, plan)
            return PrefixCache(self.model, [self.tok.bos_id, *self.tok.encode(prompt)]), None, []
        cache, verdicts_at = self._read_with_ok(title, description, graph, plan)
        ok = self.tok.id_of(STEP_OK)
        p_ok = self._p_ok(cache, verdicts_at)
        if self.verdict_bar is None:
            failing = next((i for i, p in enumerate(verdicts_at) if int(cache.prefix_logits[p - 1].argmax()) != ok), None)
        else:
            failing = next((i for i, p in enumerate(p_ok) if p < self.verdict_bar), None)
        if failing is not None:
            cache.shorten(verdicts_at[failing])
        return cache, failing, p_ok

    def _verdict(self, cache: PrefixCache, at_failing_step: bool) -> list[int]:
        """The tokens the model writes after the judged prefix: the outcome, or at the step judged
        failing its kind and sentence. A bar above 0.5 can fail a step whose likeliest verdict is
        still `ok`, so there the first token is the likeliest that opens a failure's kind."""
        openings = self.kind_openings
        if not at_failing_step or self.verdict_bar is None or not openings:  # no kind in its vocabulary: it was never taught one
            return decode(cache, [], self.tok, None, MAX_OUTCOME_TOKENS).tokens
        first = openings[int(cache.last_logits[openings].argmax())]
        return [first, *decode(cache, [first], self.tok, None, MAX_OUTCOME_TOKENS - 1).tokens]

    def _p_ok(self, cache: PrefixCache, verdicts_at: list[int]) -> list[float]:
        """p(`ok`) at each verdict position of a `_read_with_ok` pass (before the cache is shortened)."""
        ok = self.tok.id_of(STEP_OK)
        return [float(cache.prefix_logits[p - 1].float().softmax(-1)[ok]) for p in verdicts_at]

    def _read_with_ok(self, title: str, description: str, graph: dict, plan: list[str]) -> tuple[PrefixCache, list[int]]:
        """A step world model's forward pass over the task, the scene and `plan` with `ok` after
        every step, and where each `ok` token sits in it (its logits are at the position before)."""
        verdicts, tracked = (STEP_OK,) * len(plan) + (PlanEnd.SUCCESS,), self.role is Role.TRACKED_STEP_WORLD_MODEL
        tokens, verdicts_at = [self.tok.bos_id], []
        for text, written in step_world_model_segments(title, description, graph, plan, verdicts, tracked)[:-1]:
            if written:
                verdicts_at.append(len(tokens))
            tokens += self.tok.encode(text)
        return PrefixCache(self.model, tokens), verdicts_at

    def ok_probabilities(self, title: str, description: str, graph: dict, plan: list[str]) -> list[float]:
        """p(`ok`) as the verdict on each step of `plan`, every earlier verdict read as `ok`: one per
        step, or none for a whole-plan world model. The model fails a plan at the first step whose
        likeliest verdict is not `ok` (`outcome`); `embodied bench world-model` shows what a
        lower bar on these would do."""
        if not self.role.judges_steps:
            return []
        ids = model_ids(self.scheme, graph, words=(title, description), classes=self.classes)
        title, description, graph, plan = self._in_model_ids(ids, title, description, graph, plan)
        return self._p_ok(*self._read_with_ok(title, description, graph, plan))

    def predict(self, inp: PlannerInput, plan: list[str]) -> str | None:
        return self.outcome(inp.title, inp.description, inp.scene_graph, plan)[1]
