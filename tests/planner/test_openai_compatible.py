"""The openai-compatible planner against a chat-completions server this test starts on 127.0.0.1."""

import json
import re
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from embodied.episodes.config import EpisodeConfig
from embodied.evaluation.evaluate import EvalConfig, evaluate
from embodied.tasks.splits import split_tasks
from planner.base import PlannerInput, PlannerOptions
from planner.openai_compatible import WORLD_MODEL_SYSTEM, ApiError, OpenAICompatiblePlanner, answer_lines


class FakeServer:
    """Answers each chat completion with the expert plan of the task its prompt names; `fail_first`
    requests get 503 first, and with `delay` every answer comes that many seconds late."""

    def __init__(self, plans: dict[str, list[str]], fail_first: int = 0, delay: float = 0.0):
        self.plans, self.fail_left, self.delay, self.requests = plans, fail_first, delay, []
        self.wm_answer = "success\nEND"
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.requests.append({"path": self.path, "auth": self.headers.get("Authorization"), "body": body})
                if server.fail_left > 0:
                    server.fail_left -= 1
                    self.send_response(503)
                    self.end_headers()
                    return
                time.sleep(server.delay)
                if body["messages"][0]["content"] == WORLD_MODEL_SYSTEM:  # asked as a world model
                    return self._reply(server.wm_answer)
                title = re.search(r"^Task: (.*)$", body["messages"][-1]["content"], re.M).group(1)
                self._reply("```\n" + "\n".join(server.plans.get(title, ["[WALK] <nowhere> (1)"])) + "\nEND\n```")

            def _reply(self, answer: str):
                reply = {"choices": [{"message": {"role": "assistant", "content": answer}}],
                         "usage": {"prompt_tokens": 1000, "completion_tokens": 40}}  # fmt: skip
                data = json.dumps(reply).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self):
        self.httpd.shutdown()


@pytest.fixture
def tasks(small_dataset):
    return sorted(split_tasks("novel_scene", small_dataset), key=lambda t: t.id)[:3]


def _input(task) -> PlannerInput:
    from embodied.state.declared import declared_state
    from embodied.tasks.spec import task_scene

    state = declared_state(task_scene(task))
    return PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph())


def test_answers_become_plans_with_the_servers_usage_and_the_key_from_the_environment(tasks, monkeypatch):
    server = FakeServer({t.title: list(t.expert_plan) for t in tasks})
    monkeypatch.setenv("MY_KEY", "sk-test")
    try:
        planner = OpenAICompatiblePlanner(PlannerOptions(base_url=server.url, api_model="m", api_key_env="MY_KEY"))
        assert planner.plan(_input(tasks[0])) == list(tasks[0].expert_plan)
    finally:
        server.close()
    (request,) = server.requests
    assert request["path"] == "/v1/chat/completions" and request["auth"] == "Bearer sk-test"
    assert request["body"]["model"] == "m" and request["body"]["temperature"] == 0
    assert tasks[0].description in request["body"]["messages"][-1]["content"]
    assert planner.last_trace.prompt_tokens == 1000 and planner.last_trace.generated_tokens == 40
    assert "sk-test" not in json.dumps(planner.options.__dict__)


def test_a_503_is_tried_again_and_a_dead_server_is_an_api_error(tasks, monkeypatch):
    monkeypatch.setattr("planner.openai_compatible.RETRY_PAUSE_S", 0.01)
    server = FakeServer({t.title: list(t.expert_plan) for t in tasks}, fail_first=2)
    try:
        planner = OpenAICompatiblePlanner(PlannerOptions(base_url=server.url, api_model="m", retries=2))
        assert planner.plan(_input(tasks[0])) == list(tasks[0].expert_plan)
        assert len(server.requests) == 3
        server.fail_left = 5
        with pytest.raises(ApiError, match="503"):
            planner.plan(_input(tasks[0]))
    finally:
        server.close()
    slow = FakeServer({}, delay=1.0)
    try:
        with pytest.raises(ApiError, match="no answer after 2 tries"):
            OpenAICompatiblePlanner(PlannerOptions(base_url=slow.url, api_model="m", retries=1, timeout_s=0.2)).plan(_input(tasks[0]))
    finally:
        slow.close()


def test_a_closed_loop_evaluation_through_the_server(small_dataset, tasks, tmp_path):
    server = FakeServer({t.title: list(t.expert_plan) for t in tasks[:2]})  # the third task gets a line that fails
    try:
        options = PlannerOptions(base_url=server.url, api_model="m")
        cfg = EvalConfig(planner="openai-compatible", split="novel_scene", dataset=small_dataset, planner_options=options,
                         episode=EpisodeConfig(symbolic=True, feedback="env", max_corrections=1))  # fmt: skip
        summary = evaluate(cfg, tmp_path / "api.json", progress=False)
    finally:
        server.close()
    by_title = {r["title"]: r for r in map(json.loads, (tmp_path / "api.episodes.jsonl").read_text().splitlines())}
    assert all(by_title[t.title]["sr"] == 1.0 for t in tasks[:2])
    failed = by_title[tasks[2].title]
    assert failed["sr"] == 0.0 and failed["planner_calls"] == 2  # re-asked once with the feedback
    second = [r for r in server.requests if tasks[2].title in r["body"]["messages"][-1]["content"]][-1]
    assert failed["rounds"][0]["failure"] in second["body"]["messages"][-1]["content"]
    assert summary["prompt_tokens_per_episode"] > 0


def test_answers_are_cut_at_end_and_bad_options_refused():
    assert answer_lines("```\n[WALK] <a> (1)\n\nEND\n[RUN] x\n```") == ["[WALK] <a> (1)"]
    with pytest.raises(ValueError, match="--base-url"):
        OpenAICompatiblePlanner(PlannerOptions())
    with pytest.raises(ValueError, match="not an http"):
        OpenAICompatiblePlanner(PlannerOptions(base_url="ftp://x", api_model="m"))


def test_the_server_as_a_world_model_in_a_wm_loop(small_dataset, tasks, tmp_path):
    from planner.world_models import make_world_model

    server = FakeServer({t.title: list(t.expert_plan) for t in tasks})
    server.wm_answer = "PRECONDITION\nThe fridge is closed.\nEND"
    try:
        options = PlannerOptions(base_url=server.url, api_model="m")
        wm = make_world_model("openai-compatible", options)
        assert wm.predict(_input(tasks[0]), list(tasks[0].expert_plan)) == "The fridge is closed."
        server.wm_answer = "success\nEND"
        assert wm.predict(_input(tasks[0]), list(tasks[0].expert_plan)) is None
        server.wm_answer = "PRECONDITION\nThe fridge is closed.\nEND"
        episode = EpisodeConfig(symbolic=True, feedback="wm", max_corrections=1)
        cfg = EvalConfig(planner="oracle", split="novel_scene", episodes=2, dataset=small_dataset, planner_options=options,
                         world_model="openai-compatible", episode=episode)  # fmt: skip
        summary = evaluate(cfg, tmp_path / "wm.json", progress=False)
    finally:
        server.close()
    assert summary["errored_episodes"] == 0 and summary["wm_calls_per_episode"] >= 1
    assert any(r["body"]["messages"][0]["content"] == WORLD_MODEL_SYSTEM for r in server.requests)
