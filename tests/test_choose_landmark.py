from pathlib import Path

from py_trees.common import Status

from reasonnav.behaviors.choose_landmark import ChooseLandmark, closest_unvisited
from reasonnav.eplog import EpisodeLog
from reasonnav.trees.config import TreeConfig
from reasonnav.trees.harness import SimHarness
from reasonnav.vlm.base import BackendError, CallRecord, Choice
from reasonnav.vlm.factory import make_backend


class ScriptedIndexBackend:
    """Failure injection: the offline backend, but the first answers are a given bad index."""

    def __init__(self, bad: list[int]) -> None:
        self.inner = make_backend("offline")
        self.name = "scripted"
        self.bad = list(bad)
        self.asked = 0

    def choose_landmark(self, target, snapshot, map_image, use_json=True):
        self.asked += 1
        if self.bad:
            return Choice(index=self.bad.pop(0), reasoning="scripted", record=CallRecord("choose_landmark", "scripted"))
        return self.inner.choose_landmark(target, snapshot, map_image, use_json)

    def __getattr__(self, name):
        return getattr(self.inner, name)


class FailingBackend(ScriptedIndexBackend):
    def choose_landmark(self, target, snapshot, map_image, use_json=True):
        self.asked += 1
        raise BackendError("server unreachable (test)")


def test_choose_landmark_offline_logs_decision_with_image(tmp_path: Path):
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103")
    try:
        h.look(2.0)
        h.log = EpisodeLog(tmp_path / "episode.jsonl", clock=h.robot.clock)
        leaf = ChooseLandmark()
        t0 = h.robot.clock()
        assert h.run(leaf, max_time=10.0) == Status.SUCCESS
        assert h.robot.clock() - t0 >= 2.0  # modelled decision latency
        chosen = h.bank.get(h.bb.get("landmark"))
        assert not chosen.visited
        rec = h.log.of_kind("decision")[-1]
        assert rec["landmark"] == chosen.id and rec["target"] == "Room 103"
        assert rec["snapshot"] and Path(rec["image"]).is_file()
        assert rec["record"]["prompt"]
        assert h.bb.get("decisions") == 1
        # The log is on disk already (flushed as it happens).
        assert '"decision"' in (tmp_path / "episode.jsonl").read_text()
    finally:
        h.close()


def test_choose_landmark_recovers_from_bad_indices_and_backend_errors():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103")
    try:
        h.look(2.0)
        n = len(h.bank.snapshot(h.robot.pose(), 1).landmarks)
        # Invalid index, then re-ask gives a valid one.
        h.backend = ScriptedIndexBackend([n + 5])
        assert h.run(ChooseLandmark(name="Re-ask"), max_time=10.0) == Status.SUCCESS
        assert h.backend.asked == 2
        assert h.log.of_kind("recovery")[-1]["used"] == "re-ask"
        # A visited pick twice: falls back to the closest unvisited landmark.
        first = h.bank.snapshot(h.robot.pose(), 1).landmarks[0]
        h.bank.mark_visited(first.id)
        h.backend = ScriptedIndexBackend([0, 0])
        assert h.run(ChooseLandmark(name="Closest"), max_time=10.0) == Status.SUCCESS
        snap = h.bank.snapshot(h.robot.pose(), 1)
        assert h.bb.get("landmark") != first.id
        assert h.log.of_kind("recovery")[-1]["used"] == "closest"
        assert h.bb.get("landmark") == snap.landmarks[closest_unvisited(snap)].id
        # BackendError: the fallback backend answers, recorded.
        h.backend = FailingBackend([])
        runner_shared = h.shared()
        runner_shared["fallback"] = make_backend("closest")
        from reasonnav.trees.runner import TreeRunner

        leaf = ChooseLandmark(name="Fallback")
        TreeRunner(leaf, h.robot, log=h.log, **runner_shared).run(max_time=10.0)
        assert leaf.status == Status.SUCCESS
        assert "backend error" in h.log.of_kind("recovery")[-1]["problem"]
        assert h.log.of_kind("decision")[-1]["backend"] == "closest"
    finally:
        h.close()


def test_choose_landmark_with_nothing_to_choose_fails_and_no_json_allows_visited():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103", config=TreeConfig(ablation="no-json"))
    try:
        leaf = ChooseLandmark(name="Empty")
        h.robot.reset_map()
        from reasonnav.trees.runner import TreeRunner

        r = TreeRunner(leaf, h.robot, log=h.log, **h.shared())
        r.tree.tick()
        assert leaf.status == Status.FAILURE and "no landmarks" in leaf.feedback_message
        h.look(2.0)
        for lm in h.bank.snapshot(h.robot.pose(), 1).landmarks:
            if lm.category != "frontier":
                h.bank.mark_visited(lm.id)
        h.bank.set_frontiers([])
        h.backend = ScriptedIndexBackend([0])
        h.bank.frontiers = []
        ok = ChooseLandmark(name="Visited allowed")
        r = TreeRunner(ok, h.robot, log=h.log, **h.shared())
        r.run(max_time=5.0)
        # In No JSON the decider cannot tell visited from unvisited: its pick is executed as is.
        assert ok.status == Status.SUCCESS
        assert h.bank.get(h.bb.get("landmark")).visited
    finally:
        h.close()


def test_ablations_reach_the_decision():
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103", config=TreeConfig(ablation="no-signs-people"))
    try:
        h.look(2.0)
        assert h.bank.objects("sign") or h.bank.objects("person")  # still perceived ...
        assert h.run(ChooseLandmark(), max_time=10.0) == Status.SUCCESS
        names = {e["name"] for e in h.log.of_kind("decision")[-1]["snapshot"].values()}
        assert not any("sign" in n or "person" in n for n in names)  # ... but not offered to the decider
    finally:
        h.close()
    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103", config=TreeConfig(ablation="no-map-image"))
    try:
        h.look(1.0)
        seen = []

        class Spy(ScriptedIndexBackend):
            def choose_landmark(self, target, snapshot, map_image, use_json=True):
                seen.append((map_image, use_json))
                return self.inner.choose_landmark(target, snapshot, map_image, use_json)

        h.backend = Spy([])
        assert h.run(ChooseLandmark(), max_time=10.0) == Status.SUCCESS
        assert seen == [(None, True)]
        h.config = TreeConfig(ablation="no-json")
        seen.clear()
        assert h.run(ChooseLandmark(name="No JSON"), max_time=10.0) == Status.SUCCESS
        assert seen[0][0] is not None and seen[0][1] is False
    finally:
        h.close()


def test_the_backend_gets_the_robots_own_map_and_pose():
    class ContextBackend(ScriptedIndexBackend):
        def set_context(self, **context):
            self.context = context
            self.inner.set_context(**context)

    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103")
    try:
        h.look(2.0)
        h.backend = ContextBackend([])
        assert h.run(ChooseLandmark(), max_time=10.0) == Status.SUCCESS
        grid, pose = h.backend.context["grid"], h.backend.context["robot"]
        assert grid.shape == h.robot.occupancy().shape and grid.free_mask().any()
        assert abs(pose.x - h.robot.pose().x) < 0.5
    finally:
        h.close()


def test_the_backend_sees_the_bank_as_it_was_when_the_decision_began():
    # The stream moves landmarks (each detection refines a position) while the decision call runs
    # in its worker thread; what the backend reasons over must not depend on how the threads interleave.
    import threading

    release = threading.Event()
    seen: dict[str, list] = {}

    class SlowBackend(ScriptedIndexBackend):
        def choose_landmark(self, target, snapshot, map_image, use_json=True):
            release.wait(10.0)
            seen["positions"] = [lm.position for lm in snapshot.landmarks]
            seen["labels"] = [lm.info.get("label") for lm in snapshot.landmarks]
            return self.inner.choose_landmark(target, snapshot, map_image, use_json)

    h = SimHarness("small", start=(6.0, 1.2, 0.0), goal="103")
    try:
        h.look(2.0)
        h.backend = SlowBackend([])
        leaf = ChooseLandmark()
        moved: dict[str, tuple] = {}

        def move_while_the_call_runs() -> bool:
            if leaf._call is not None and not release.is_set():
                lm = h.bank.objects()[0]
                moved["before"] = lm.position
                lm.position = (lm.position[0] + 5.0, lm.position[1], lm.position[2])  # as Tracker._write does
                lm.info["label"] = "moved"  # as a skill's attach would
                moved["after"] = lm.position
                release.set()
            return False

        assert h.run(leaf, max_time=10.0, until=move_while_the_call_runs) == Status.SUCCESS
        assert moved, "the decision call never ran"
        assert moved["before"] in seen["positions"] and moved["after"] not in seen["positions"]
        assert "moved" not in seen["labels"]
    finally:
        release.set()
        h.close()
