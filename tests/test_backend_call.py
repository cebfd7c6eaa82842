import time

from reasonnav.behaviors.backend_call import CallTracker, PendingCall
from reasonnav.vlm.base import CallRecord, Note


def _slow(value):
    time.sleep(0.05)
    return Note(text=value, record=CallRecord("write_note", "test", latency_s=0.05))


def test_pending_call_waits_for_the_modelled_latency_on_the_robot_clock():
    tracker = CallTracker()
    call = PendingCall(_slow, ("hi",), started=10.0, latency=2.0, tracker=tracker)
    assert not call.ready(10.0)
    assert tracker.hold(10.5) is False  # modelled time not up yet: the world keeps running
    call.future.result(timeout=5)
    assert not call.ready(11.9)
    assert call.ready(12.0)
    assert call.result().text == "hi"
    assert tracker.completed == 1 and tracker.in_flight == 0


def test_tracker_holds_the_clock_while_a_call_is_still_computing():
    tracker = CallTracker()
    call = PendingCall(_slow, ("x",), started=0.0, latency=0.0, tracker=tracker)
    held = tracker.hold(0.1)
    tracker.wait(5.0)
    assert held or call.future.done()
    assert tracker.hold(0.1) is False
    measured = PendingCall(_slow, ("y",), started=0.0, latency=None, tracker=tracker)
    measured.future.result(timeout=5)
    assert not measured.ready(0.01) and measured.ready(0.06)
    measured.abandon()
    assert tracker.in_flight == 1  # the first call is still registered until collected
    call.result()
    assert tracker.in_flight == 0
