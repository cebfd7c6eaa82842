import py_trees
from py_trees.common import Status

from reasonnav.behaviors.listen import Listen
from reasonnav.behaviors.speak import Speak
from reasonnav.behaviors.write_note import NO_ANSWER_NOTE, WriteNote
from reasonnav.perception.landmarks import CARDINALS
from reasonnav.trees.harness import SimHarness


def test_write_note_in_cardinal_directions_from_the_nurse():
    h = SimHarness("small", start=(7.9, 1.2, 0.0), goal="101")
    try:
        h.look(1.0)
        person = h.nearest("person", (9.0, 1.2), 1.0)
        assert person is not None
        h.bb.set("question", "Hi, I am a delivery robot! Do you know where Room 101 is?")
        seq = py_trees.composites.Sequence(
            name="Ask", memory=True, children=[Speak(), Listen(timeout=10.0), WriteNote()]
        )
        assert h.run(seq, max_time=40.0, landmark=person.id) == Status.SUCCESS
        note = h.bank.get(person.id).info["note"]
        print(h.bb.get("conversation"), "->", note)
        # The nurse says "behind you / on your left" relative to a robot facing East: 101 lies West.
        assert any(c in note for c in CARDINALS)
        assert "West" in note
        assert not any(w in note.lower() for w in (" left", " right")), note

        # No answer: no backend call, the note says no information was gained.
        calls = len(h.log.of_kind("backend_call"))
        h.bb.set("heard", "")
        assert h.run(WriteNote(name="Note silence"), max_time=3.0, landmark=person.id) == Status.SUCCESS
        assert h.bank.get(person.id).info["note"] == NO_ANSWER_NOTE
        assert len(h.log.of_kind("backend_call")) == calls
    finally:
        h.close()
