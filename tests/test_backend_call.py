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
    assert tracker.hold(0.1) is True  # done but not collected: one more tick at this robot time
    assert tracker.hold(0.1) is False  # only once: an orphaned call does not hold the clock for ever
    measured = PendingCall(_slow, ("y",), started=0.0, latency=None, tracker=tracker)
    measured.future.result(timeout=5)
    assert not measured.ready(0.01) and measured.ready(0.06)
    measured.abandon()
    assert tracker.in_flight == 1  # the first call is still registered until collected
    call.result()
    assert tracker.in_flight == 0


def test_a_call_is_collected_at_the_first_tick_its_time_is_up_however_late_it_finished():
    """The runner's step: tick (the leaf polls), then ask the tracker whether to hold the clock.

    A call that finishes after the leaf polled in that tick (during the rest of the tick) must
    not cost a tick of robot time: the episode would depend on the host's speed.
    """
    import threading

    for finish_during_the_tick in (False, True):
        tracker = CallTracker()
        gate = threading.Event()

        def work(gate: threading.Event = gate) -> Note:
            gate.wait(5.0)
            return Note(text="ok", record=CallRecord("write_note", "test"))

        call = PendingCall(work, (), started=0.0, latency=0.2, tracker=tracker)
        now, collected = 0.0, None
        for _ in range(50):
            if call.ready(now):  # the leaf's poll in this tick
                call.result()
                collected = now
                break
            if now >= 0.2 - 1e-9:
                if finish_during_the_tick:
                    gate.set()
                    call.future.result(timeout=5)  # finished after the poll, before the hold check
                else:
                    threading.Timer(0.02, gate.set).start()  # still computing at the hold check
            if tracker.hold(now):
                tracker.wait(1.0)
            else:
                now = round(now + 0.1, 6)
        assert collected == 0.2, (finish_during_the_tick, collected)
        assert tracker.in_flight == 0
