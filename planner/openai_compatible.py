"""`openai-compatible`: a planner whose model runs behind an OpenAI-compatible server (vLLM,
llama.cpp's server, a hosted API) and is asked over HTTP.

    embodied evaluate --planner openai-compatible --base-url http://127.0.0.1:8000/v1 --api-model my-model \
        --split novel_scene --symbolic --feedback env --json runs/eval/api.json

Each call sends one chat completion (`POST {base_url}/chat/completions`, temperature 0, the
planner's seed) whose user turn is the text the learned planners read (`planner.lm.text`): the
task, the scene lines, the last `history` feedback sentences, and the last plan as the draft to
improve (`Null` at first). The answer's script lines up to `END` are the plan; code fences and
blank lines are dropped, and anything else is executed as written (a malformed line comes back as
feedback). The key is read from the environment variable `api_key_env` names (OPENAI_API_KEY by
default) at each request and is never part of the options, a manifest or a run's identity. A
timeout, a refused connection, 429 or a 5xx is tried again `retries` times with a doubling pause;
any other error, or the last try's, raises `ApiError` (the evaluation records the episode as
errored and runs it again on resume). The server's token usage goes into `last_trace`, so the
summary's prompt and generated tokens count what the server counted. `OpenAICompatibleWorldModel`
asks the same server what executing a plan would say (`--world-model openai-compatible`).
Standard library only.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request

from embodied.errors import UsageError
from planner.base import PlannerInput, PlannerOptions, PlanTrace
from planner.lm.text import prompt_text, script_lines, world_model_prompt, written_outcome

SYSTEM = "You plan for a household robot. Answer with script lines only, one action per line, and end with END."
WORLD_MODEL_SYSTEM = (
    "You predict what a household robot's executor says of a plan. Answer the outcome's kind on one line "
    "(success, goal_unmet, or a failure kind such as PRECONDITION), the executor's sentence on the next, then END."
)
MAX_ANSWER_TOKENS = 512  # a 30-step plan is about 400 tokens of a typical BPE vocabulary
RETRY_PAUSE_S = 0.5  # the first pause; each further try waits twice as long
RETRYABLE_STATUS = (408, 429, 500, 502, 503, 504)


class ApiError(RuntimeError):
    """The server did not give an answer (after the retries)."""


def answer_lines(text: str) -> list[str]:
    """A model's answer as script lines: fences and blank lines dropped, cut at `END` (`text.script_lines`)."""
    return script_lines(text.splitlines())[0]


class ChatClient:
    """`POST {base_url}/chat/completions` with timeouts and retries; the key read from the environment."""

    def __init__(self, options: PlannerOptions):
        if not options.base_url or not options.api_model:
            raise UsageError("openai-compatible needs --base-url (e.g. http://127.0.0.1:8000/v1) and --api-model (the served model's name)")
        if not options.base_url.startswith(("http://", "https://")):
            raise UsageError(f"--base-url {options.base_url!r} is not an http:// or https:// address")
        self.url = options.base_url.rstrip("/") + "/chat/completions"
        self.options = options

    def complete(self, messages: list[dict]) -> tuple[str, dict]:
        """(the answer's text, the server's usage) of one chat completion."""
        o = self.options
        body = json.dumps({"model": o.api_model, "messages": messages, "temperature": 0, "max_tokens": MAX_ANSWER_TOKENS,
                           "seed": o.seed}).encode()  # fmt: skip
        headers = {"Content-Type": "application/json"}
        if key := os.environ.get(o.api_key_env):
            headers["Authorization"] = f"Bearer {key}"
        for attempt in range(o.retries + 1):
            try:
                with urllib.request.urlopen(urllib.request.Request(self.url, body, headers), timeout=o.timeout_s) as r:
                    reply = json.loads(r.read())
                return reply["choices"][0]["message"]["content"] or "", reply.get("usage") or {}
            except urllib.error.HTTPError as e:
                if e.code not in RETRYABLE_STATUS or attempt == o.retries:
                    raise ApiError(f"{self.url} answered {e.code} {e.reason}") from None
            except (urllib.error.URLError, TimeoutError, ConnectionError) as e:
                if attempt == o.retries:
                    raise ApiError(f"{self.url}: no answer after {o.retries + 1} tries ({getattr(e, 'reason', e)})") from None
            except (KeyError, IndexError, TypeError, json.JSONDecodeError) as e:
                raise ApiError(f"{self.url} gave no chat completion ({type(e).__name__}: {e})") from None
            time.sleep(RETRY_PAUSE_S * 2**attempt)
        raise AssertionError("unreachable")


class OpenAICompatiblePlanner:
    name = "openai-compatible"

    def __init__(self, options: PlannerOptions):
        self.client, self.options = ChatClient(options), options
        self.last_trace: PlanTrace | None = None

    def messages(self, inp: PlannerInput) -> list[dict]:
        draft = inp.previous_plans[-1] if inp.previous_plans else None
        prompt = prompt_text(inp.title, inp.description, inp.scene_graph, inp.feedback, self.options.history, draft)
        return [{"role": "system", "content": SYSTEM}, {"role": "user", "content": prompt}]

    def plan(self, inp: PlannerInput) -> list[str]:
        text, usage = self.client.complete(self.messages(inp))
        lines = answer_lines(text)
        # forward passes are the server's business: 0, as the summary cannot know them
        self.last_trace = PlanTrace((tuple(lines),), False, 0, int(usage.get("completion_tokens", 0)),
                                    prompt_tokens=int(usage.get("prompt_tokens", 0)))  # fmt: skip
        return lines


class OpenAICompatibleWorldModel:
    """The same server as a world model (`--world-model openai-compatible`, with `--base-url` and
    `--api-model`): it reads the learned world model's prompt and answers the outcome's kind, then
    the sentence; `success` (or an empty answer) is a predicted success."""

    name = "openai-compatible"

    def __init__(self, options: PlannerOptions):
        self.client = ChatClient(options)

    def predict(self, inp: PlannerInput, plan: list[str]) -> str | None:
        prompt = world_model_prompt(inp.title, inp.description, inp.scene_graph, plan)
        text, _ = self.client.complete([{"role": "system", "content": WORLD_MODEL_SYSTEM}, {"role": "user", "content": prompt}])
        return written_outcome(answer_lines(text))[1]
