"""Where an episode's actions run: physics (the skills) or the symbolic executor.

Both backends expose the same five things: `state()` (the symbolic state now), `execute(action)`
(a `SkillResult` with the feedback sentence), `reset()` (the world back to the task's start, for
re-planning from the start), `sim_seconds` (over all resets) and `close()`. The physical backend
builds the task's scene (initial edits applied), lets it settle, and can stream a captioned video
from a camera that follows the robot.
"""

from __future__ import annotations

from pathlib import Path

from embodied.execution.symbolic import SymbolicExecutor
from embodied.scene.spec import SceneSpec
from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from embodied.tasks.spec import TaskSpec, task_scene
from skills.actions import Action
from skills.results import SkillResult


class SymbolicBackend:
    kind = "symbolic"

    def __init__(self, task: TaskSpec, scene: SceneSpec | None = None):
        self._start = declared_state(scene or task_scene(task))  # immutable: every reset starts from it
        self.executor = SymbolicExecutor(self._start)
        self.sim_seconds = 0.0

    def state(self) -> SymbolicState:
        return self.executor.state

    def reset(self) -> None:
        """A fresh executor at the task's start (nothing held, no remembered grasp origins)."""
        self.executor = SymbolicExecutor(self._start)

    def execute(self, action: Action, caption: str = "") -> SkillResult:
        return self.executor.execute(action)

    def end_card(self, lines: list[str], ok: bool) -> None:
        return None  # no video

    def close(self) -> None:
        return None


class PhysicalBackend:
    kind = "physical"

    def __init__(self, task: TaskSpec, video: Path | None = None, settle_seconds: float = 1.0, video_fps: int = 10,
                 scene: SceneSpec | None = None):  # fmt: skip
        from embodied.physics.world import World

        self.task_id, self.settle_seconds = task.id, settle_seconds
        self.world = World.from_spec(scene or task_scene(task))
        self._sim_before = 0.0  # simulated seconds of the rounds before the last reset
        self.recorder = None
        self._start_world()
        if video is not None:
            from embodied.render.video import VideoRecorder

            self.recorder = VideoRecorder(self.world.model, fps=video_fps, path=video)
            self.executor.frame_hooks.append(self.recorder)
            self.recorder.add_frame(self.world.data, f"{task.title}: {task.description}", repeat=video_fps)

    def _start_world(self) -> None:
        """Settle the world from its initial keyframe and give it a fresh skill executor."""
        from skills.executor import SkillExecutor

        settled = self.world.settle(self.settle_seconds)
        if not settled.stable:  # the house itself is broken: no episode can start in it
            raise RuntimeError(f"task {self.task_id}: the physics became unstable while the house settled; its scene is broken")
        self._t0 = self.world.time
        self.executor = SkillExecutor(self.world)  # fresh: no held object, grasp welds or controller targets from before
        if self.recorder is not None:
            self.executor.frame_hooks.append(self.recorder)

    def reset(self) -> None:
        """The world back to the task's start: the initial keyframe (robot at its start, welds off),
        settled as at the start, so the same house the first round began in."""
        self._sim_before = self.sim_seconds
        self.world.reset()
        self._start_world()
        if self.recorder is not None:
            self.recorder.add_frame(self.world.data, "back to the task's start; the new plan runs from here", repeat=self.recorder.fps)

    @property
    def sim_seconds(self) -> float:
        return self._sim_before + self.world.time - self._t0

    def state(self) -> SymbolicState:
        return self.world.state()

    def execute(self, action: Action, caption: str = "") -> SkillResult:
        if self.recorder is not None:  # the camera keeps the action's objects in view too
            nodes = self.world.scene.index.nodes
            things = [nodes[n] for n in action.args if n in nodes and nodes[n].kind in ("fixture", "prop", "door")]  # not a room
            self.recorder.set_focus(tuple(t.body_id for t in things if t.body_id is not None))
        result = self.executor.execute(action)
        if self.recorder is not None:  # hold the outcome on screen for a second, green or red
            self.recorder.note, self.recorder.note_ok = result.message, result.success
            self.recorder.add_frame(self.world.data, caption, repeat=self.recorder.fps)
            self.recorder.note = ""
        return result

    def end_card(self, lines: list[str], ok: bool) -> None:
        """The video's last seconds: a still that says what the episode came to."""
        if self.recorder is not None:
            self.recorder.card(lines, ok)

    def note(self, caption: str, message: str) -> None:
        """Show a line that never reached the robot (a parse error) in the video."""
        if self.recorder is not None:
            self.recorder.note, self.recorder.note_ok = message, False
            self.recorder.add_frame(self.world.data, caption, repeat=self.recorder.fps)
            self.recorder.note = ""

    def close(self) -> Path | None:
        path = None
        if self.recorder is not None:
            path = self.recorder.save()
            self.recorder.close()
        return path


def make_backend(
    task: TaskSpec, symbolic: bool, video: Path | None = None, scene: SceneSpec | None = None
) -> SymbolicBackend | PhysicalBackend:
    """`scene` overrides the task's scene reference (a hand-built scene, with its edits already applied)."""
    return SymbolicBackend(task, scene) if symbolic else PhysicalBackend(task, video, scene=scene)
