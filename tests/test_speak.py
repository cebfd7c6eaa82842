from py_trees.common import Status

from reasonnav.behaviors.speak import Speak
from reasonnav.trees.harness import SimHarness


def test_speak_fixed_and_blackboard_text():
    h = SimHarness("small", start=(7.9, 1.2, 0.0), goal="103")
    try:
        leaf = Speak(name="Ask", text="Hi, I am a delivery robot! Do you know where Room {room} is?", text_key=None)
        t0 = h.robot.clock()
        assert h.run(leaf, max_time=10.0, with_stream=False) == Status.SUCCESS
        # Speech takes robot time (words / speech rate), the leaf waited for it.
        assert h.robot.clock() - t0 > 2.0
        said = [d for d in h.robot.dialogue if d["speaker"] == "robot"]
        assert said[-1]["text"] == "Hi, I am a delivery robot! Do you know where Room 103 is?"
        assert said[-1]["to"] is not None  # the nurse in front was addressed
        assert h.bb.get("conversation").startswith("Robot: Hi, I am")

        h.bb.set("question", "Hello?")
        assert h.run(Speak(name="From blackboard"), max_time=5.0, with_stream=False) == Status.SUCCESS
        assert h.robot.dialogue[-1]["text"] == "Hello?" or any(d["text"] == "Hello?" for d in h.robot.dialogue)

        h.bb.set("question", "")
        empty = Speak(name="Nothing")
        assert h.run(empty, max_time=2.0, with_stream=False) == Status.FAILURE
    finally:
        h.close()
