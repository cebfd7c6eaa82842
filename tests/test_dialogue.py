import pytest

from reasonnav.vlm.dialogue import (
    NO_INFO_NOTE,
    choose_interaction,
    compose_note,
    parse_directory_answer,
    write_note,
)
from reasonnav.vlm.reasoner import parse_note_legs


def convo(answer):
    return f"Robot: Hi, I am a delivery robot! Do you know where Room 3027 is?\nPerson: {answer}"


def test_choose_interaction():
    assert choose_interaction(None, "None") == 1
    assert choose_interaction("", "None") == 1
    assert choose_interaction("Dr. Lee", "None") == 3
    assert choose_interaction("Dr. Lee", "Dr. Lee is in room 3027") == 2
    assert choose_interaction("Room 3027", "None") == 2


@pytest.mark.parametrize(
    "facing, answer, note",
    [
        (
            "North",
            "Turn left and go about 20 metres, then turn right; it's the second door on your right.",
            "Note: Go West about 20 m, then North; the room is the second door on the East side.",
        ),
        (
            "North",
            "Go straight ahead about 20 metres, then turn left and go about 10 metres; it's the third door "
            "on your right.",
            "Note: Go North about 20 m, then West about 10 m; the room is the third door on the North side.",
        ),
        (
            "East",
            "It's behind you: turn around and walk about 15 metres, then turn right; you'll see it on your left.",
            "Note: Go West about 15 m, then North; the room is on the West side.",
        ),
        (
            "South",
            "Turn around and go back about 20 metres, and it's straight ahead of you.",
            "Note: Go North about 20 m; the room is straight ahead, at the North end.",
        ),
        ("West", "The radiology area is to your left, down that hallway.", "Note: Go South."),
        ("North", "It's right here, on your left.", "Note: The room is right here, on the West side."),
        ("North", "It's on the fourth floor, take the elevator.", "Note: It is on floor 4; take the elevator."),
    ],
)
def test_notes_in_cardinals(facing, answer, note):
    assert write_note("Room 3027", facing, convo(answer)) == note


@pytest.mark.parametrize(
    "answer",
    [
        "Sorry, I don't know the answer to that question.",
        "Sorry, what do you mean?",
        "",
        "I'm afraid I don't know, sorry.",
    ],
)
def test_no_information(answer):
    assert write_note("Room 3027", "North", convo(answer)) == NO_INFO_NOTE


def test_note_round_trips_into_reasoner_legs():
    note = compose_note("Room 3027", "North", "Turn right and go about 12 metres, then turn left.")
    assert note == "Note: Go East about 12 m, then North."
    legs = parse_note_legs(note)
    assert [(x.cardinal, x.distance) for x in legs] == [("East", 12.0), ("North", None)]


def test_bad_facing_is_clear():
    with pytest.raises(ValueError, match="robot_facing"):
        write_note("Room 3027", "Up", convo("go left"))


def test_directory_answers():
    assert parse_directory_answer("Person: Dr. Lee's office is room 3027, on floor 3.") == "3027"
    assert parse_directory_answer("Dr. Kim is in room b214.") == "B214"
    assert parse_directory_answer("Robot: which room # Dr. Lee is in?\nPerson: Sorry, I don't know.") is None
    assert parse_directory_answer("") is None
