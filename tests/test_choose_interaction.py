import pytest
from py_trees.common import Status

from reasonnav.behaviors.choose_interaction import QUESTIONS, ChooseInteraction, question_text
from reasonnav.trees.harness import SimHarness


def test_question_texts_are_the_papers():
    assert question_text(1, None) == "Hi, I am a delivery robot! How can I help you?"
    assert question_text(2, "Room 3027") == "Hi, I am a delivery robot! Do you know where Room 3027 is?"
    assert question_text(3, "Dr. Lee") == "Hi, I am a delivery robot! Do you know which room # Dr. Lee is in?"
    with pytest.raises(ValueError):
        question_text(4, "x")
    assert len(QUESTIONS) == 3


def test_choose_interaction_with_the_offline_backend():
    h = SimHarness("small", start=(7.9, 1.2, 0.0))
    try:
        cases = [("103", 2, "Do you know where Room 103 is?"), ("Dr. Lee", 3, "which room # Dr. Lee is in?"),
                 (None, 1, "How can I help you?")]
        for goal, kind, text in cases:
            h.set_goal(goal)
            leaf = ChooseInteraction(name=f"Choose for {goal}")
            t0 = h.robot.clock()
            assert h.run(leaf, max_time=10.0, with_stream=False) == Status.SUCCESS
            assert h.robot.clock() - t0 >= 2.0  # modelled latency
            assert h.bb.get("interaction") == kind, goal
            assert h.bb.get("question").endswith(text)
    finally:
        h.close()
