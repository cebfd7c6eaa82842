from py_trees.common import Status

from reasonnav.behaviors.press_button import PressButton
from reasonnav.trees.harness import SimHarness


def test_press_call_button_near_and_far():
    h = SimHarness("two_floor", start=(11.3, 1.0, 0.0))
    try:
        leaf = PressButton()
        assert h.run(leaf, max_time=1.0, with_stream=False) == Status.SUCCESS
        assert h.log.of_kind("press")[-1] == {**h.log.of_kind("press")[-1], "button": "call", "pressed": True}
        assert any("pressed call" in d["text"] for d in h.robot.dialogue)
    finally:
        h.close()
    h = SimHarness("two_floor", start=(2.0, 1.2, 0.0))
    try:
        leaf = PressButton(name="Too far")
        assert h.run(leaf, max_time=1.0, with_stream=False) == Status.FAILURE
        assert "no reachable 'call' button" in leaf.feedback_message
        # Unknown target floor: fails cleanly; a floor button outside a car presses nothing.
        assert h.run(PressButton(name="Unknown floor", target="floor:{target_floor}"), max_time=1.0,
                     with_stream=False) == Status.FAILURE
        h.set_goal("204")
        assert h.run(PressButton(name="Floor", target="floor:{target_floor}"), max_time=1.0,
                     with_stream=False) == Status.FAILURE
    finally:
        h.close()
