"""A Gymnasium environment over the benchmark: text actions in, text feedback out.

    import gymnasium as gym, embodied.gym_env
    env = gym.make("embodied/Household-v0", split="train", symbolic=True)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step("[WALK] <fridge> (92)")

Observation: the task and the scene description (and, after a step, that step's feedback sentence
first), always inside `observation_space`: printable ASCII (other characters become "?") and at
most `MAX_OBSERVATION` characters (a longer one is cut, ending in a note that it was). Action: one
script line. Reward: 1.0 on the step that makes every goal condition hold, else 0.0; the episode
then terminates. `truncated` when `max_steps` actions were taken. A malformed line costs a step
and returns its feedback. An ended episode must be reset (Gymnasium's convention): `step` after
it ended, or before the first `reset`, raises `gymnasium.error.ResetNeeded`. `info` carries the step result, the goal-condition
rate and the task id. `symbolic=False` executes every action in physics; `tasks` and `scene`
replace the split (a hand-built scene, used for every task).
"""

from __future__ import annotations

import string
from typing import Any

import gymnasium as gym
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from embodied.episodes.backends import make_backend
from embodied.episodes.metrics import goal_condition_rate
from embodied.scene.spec import SceneSpec
from embodied.script.actions import parse_action
from embodied.script.parser import ParseIssue
from embodied.tasks.spec import TaskSpec

ENV_ID = "embodied/Household-v0"
MAX_OBSERVATION = 200_000  # characters; the scene text of the largest generated house is under 10,000
MAX_ACTION = 1_000  # characters
CHARSET = string.printable
_CUT_NOTE = "\n[observation cut at {n} characters]"


def to_charset(text: str, limit: int = MAX_OBSERVATION) -> str:
    """`text` inside a `spaces.Text(limit, CHARSET)`: unknown characters become "?", and a text
    longer than `limit` is cut, ending in a note that it was."""
    allowed = set(CHARSET)
    text = "".join(c if c in allowed else "?" for c in text)
    if len(text) > limit:
        note = _CUT_NOTE.format(n=limit)
        text = text[: limit - len(note)] + note
    return text


class HouseholdTextEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, split: str = "train", symbolic: bool = True, dataset: str | None = None, max_steps: int = 60,
                 tasks: list[TaskSpec] | None = None, scene: SceneSpec | None = None):  # fmt: skip
        from embodied.tasks.splits import split_tasks

        self.tasks = sorted(tasks if tasks is not None else split_tasks(split, dataset), key=lambda t: t.id)
        if not self.tasks:
            raise ValueError(f"split {split!r} has no tasks")
        self.symbolic, self.max_steps, self.scene = symbolic, max_steps, scene
        self.observation_space = spaces.Text(max_length=MAX_OBSERVATION, charset=CHARSET)
        self.action_space = spaces.Text(max_length=MAX_ACTION, charset=CHARSET)
        self.task: TaskSpec | None = None
        self.backend = None
        self.steps = 0
        self.ended = True  # no episode until `reset`

    def _observation(self, feedback: str = "") -> str:
        assert self.task is not None and self.backend is not None
        head = f"Feedback: {feedback}\n" if feedback else ""
        return to_charset(f"{head}Task: {self.task.title}\nDescription: {self.task.description}\nScene:\n{self.backend.state().describe()}")

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[str, dict]:
        super().reset(seed=seed)
        options = options or {}
        if self.backend is not None:
            self.backend.close()
        if "task_id" in options:
            match = [t for t in self.tasks if t.id == options["task_id"]]
            if not match:
                raise KeyError(f"no task {options['task_id']!r} in this environment's split")
            self.task = match[0]
        else:
            self.task = self.tasks[int(self.np_random.integers(len(self.tasks)))]
        self.backend = make_backend(self.task, self.symbolic, scene=self.scene)
        self.steps = 0
        self.ended = False
        return self._observation(), {"task_id": self.task.id, "gcr": goal_condition_rate(self.task.goal, self.backend.state())}

    def step(self, action: str) -> tuple[str, float, bool, bool, dict]:
        if self.task is None or self.backend is None or self.ended:
            raise ResetNeeded("the episode has ended (or never started); call reset() before step()")
        self.steps += 1
        act = parse_action(str(action))
        if isinstance(act, ParseIssue):
            info: dict[str, Any] = {"success": False, "kind": "INVALID_ARGUMENT", "message": act.message}
        else:
            r = self.backend.execute(act)
            info = {"success": r.success, "kind": r.kind.value, "message": r.message, "sim_seconds": r.sim_seconds}
        state = self.backend.state()
        gcr = goal_condition_rate(self.task.goal, state)
        info.update(task_id=self.task.id, gcr=gcr)
        terminated = gcr == 1.0
        truncated = not terminated and self.steps >= self.max_steps
        self.ended = terminated or truncated
        return self._observation(info["message"]), float(terminated), terminated, truncated, info

    def close(self) -> None:
        if self.backend is not None:
            self.backend.close()
            self.backend = None


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=HouseholdTextEnv)
