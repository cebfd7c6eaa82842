import py_trees
from py_trees.common import Status

from reasonnav.behaviors.listen import Listen
from reasonnav.behaviors.speak import Speak
from reasonnav.trees.harness import SimHarness


def test_listen_to_the_nurse_and_to_silence():
    h = SimHarness("small", start=(7.9, 1.2, 0.0), goal="103")
    try:
        h.bb.set("question", "Hi, I am a delivery robot! Do you know where Room 103 is?")
        talk = py_trees.composites.Sequence(name="Talk", memory=True, children=[Speak(), Listen(timeout=10.0)])
        assert h.run(talk, max_time=25.0, with_stream=False) == Status.SUCCESS
        heard = h.bb.get("heard")
        print(heard)
        assert heard and "sorry" not in heard.lower()
        assert "\nPerson: " in h.bb.get("conversation")
    finally:
        h.close()
    # Nobody in front (facing the west end of the corridor): "" is recorded as no answer, still SUCCESS.
    h = SimHarness("small", start=(2.0, 1.2, 180.0), goal="103")
    try:
        h.bb.set("question", "Hi, I am a delivery robot! Do you know where Room 103 is?")
        talk = py_trees.composites.Sequence(name="Talk", memory=True, children=[Speak(), Listen(timeout=3.0)])
        assert h.run(talk, max_time=15.0, with_stream=False) == Status.SUCCESS
        assert h.bb.get("heard") == ""
        assert h.log.of_kind("dialogue")[-1]["no_answer"] is True
    finally:
        h.close()
