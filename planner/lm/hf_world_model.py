"""Any local Hugging Face causal LM as a world model (`--world-model PATH` of a model folder, or of
a LoRA adapter `embodied train world-model --model PATH --lora-r N` wrote).

It reads the learned world model's prompt (`text.world_model_prompt`: the task, the scene with
states and hosts, the plan, `The outcome:`), inside the model's chat template where it has one
(`world_model_ids`, the tokens LoRA training feeds too), and writes the outcome's kind on one line
and the executor's sentence on the next, as the project's WORLD_MODEL role does; `success` (or
nothing at all) is a predicted success. Decoding is greedy and unconstrained, so what an
instruction-tuned model writes is what the planner is told.
"""

from __future__ import annotations

from pathlib import Path

from planner.base import PlannerInput
from planner.lm.decoding import PrefixCache, decode
from planner.lm.hf import HFCodec, load_hf_model, model_hash
from planner.lm.prompt_frame import PlainFrame, chat_frame
from planner.lm.text import world_model_prompt, written_outcome
from planner.lm.world_model import MAX_OUTCOME_TOKENS


def world_model_ids(codec: HFCodec, frame: PlainFrame, title: str, description: str, graph: dict,
                    plan: list[str] | tuple[str, ...]) -> tuple[list[int], list[int]]:  # fmt: skip
    """(prefix ids, ids after it) the model reads before it writes the outcome: the framed prompt, then the frame's closing text."""
    prefix = codec.prefix_ids(frame.before + world_model_prompt(title, description, graph, plan))
    return prefix, codec.encode(frame.after) if frame.after else []


class HFWorldModel:
    name = "hf"

    def __init__(self, folder: Path, device: str = "cpu", dtype: str = "float32", lora: str | None = None):
        self.model, self.tok = load_hf_model(str(folder), device, dtype, lora)
        self.frame, self.device, self.checkpoint_hash = chat_frame(self.tok.hf), device, model_hash(str(folder), lora)

    def outcome(self, inp: PlannerInput, plan: list[str]) -> tuple[str, str | None]:
        """(kind as the executor names it, sentence | None) the model writes for `plan`."""
        prefix, after = world_model_ids(self.tok, self.frame, inp.title, inp.description, inp.scene_graph, plan)
        written = decode(PrefixCache(self.model, prefix, self.device), after, self.tok, None, MAX_OUTCOME_TOKENS)
        return written_outcome(self.tok.decode_lines(written.tokens)[0])

    def predict(self, inp: PlannerInput, plan: list[str]) -> str | None:
        return self.outcome(inp, plan)[1]
