import pytest

from reasonnav.prompts import PROMPT_DIR, PROMPT_NAMES
from reasonnav.vlm.prompts import PromptError, load_prompt, placeholders, render


def test_every_prompt_file_exists_and_loads():
    for name in PROMPT_NAMES:
        assert (PROMPT_DIR / f"{name}.txt").is_file()
        assert load_prompt(name).strip()


def test_system_prompt_verbatim():
    assert render("system") == (
        "You are ChatGPT, a large language model trained by OpenAI.\n"
        "Follow the user's instructions carefully.\n"
        "Respond concisely, informatively, and helpfully.\n"
        "If you're unsure about an answer, say so.\n"
        "You have strong reasoning capabilities."
    )


def test_choose_landmark_golden():
    text = render("choose_landmark", target="Room 3027", vlm_keypt_dict='{"0": {"name": "a door"}}')
    assert text.startswith("You are a robot (")
    assert "trying to find Room 3027." in text
    assert "The map is North up, and the borders are labeled with cardinal directions N, S, E, W." in text
    assert 'Visited doors are named in the format "Visited_a door_X", where X is the room number.' in text
    assert "skip doors 101, 102, etc." in text
    # The example dict shows single braces once rendered (the template doubles them).
    assert "directions={'North':['Room 3326-3340'], 'North-East':[], 'East':[]," in text
    assert "{{" not in text.split("JSON:")[0] and "}}" not in text.split("JSON:")[0]
    assert '**Do not choose landmarks that are already visited (i.e. names that look like "Visited_obj_id"**.' in text
    assert "Chosen landmark: [3]" in text
    assert text.endswith('JSON:\n{"0": {"name": "a door"}}')
    assert "\\" not in text  # no LaTeX escapes left


def test_read_label_and_sign_golden():
    assert render("read_label").splitlines()[0] == (
        "What is the door number in the image? Return only the number and confidence score (to 2 decimal places), "
        "separated by a semicolon."
    )
    assert "If you can see the sign but you can't read the numbers, return -2; confidence score." in render(
        "read_label"
    )
    assert "{'left': [content], 'right': [content], 'forward': [content], 'backwards': [content]}" in render(
        "read_sign"
    )


def test_interaction_and_note_golden():
    text = render("choose_interaction", goal="Room 3027", learned_info="None")
    assert text.startswith("You are a delivery robot the current goal: Room 3027.")
    assert '3. "Do you know which room # Room 3027 is in?" (This is used to get directory information)' in text
    note = render("write_note", goal="Room 3027", robot_facing="North", conversation_history="Robot: hi\nPerson: left")
    assert "You are facing North." in note
    assert 'Return only the output in the format "Note: note to self". Do not include quotations.' in note
    assert note.endswith("Conversation:\nRobot: hi\nPerson: left")


def test_placeholders_named():
    assert {"target", "vlm_keypt_dict"} <= placeholders("choose_landmark")
    assert {"goal", "learned_info"} <= placeholders("choose_interaction")
    assert {"goal", "robot_facing", "conversation_history"} <= placeholders("write_note")


def test_missing_placeholder_is_a_clear_error():
    with pytest.raises(PromptError, match="vlm_keypt_dict"):
        render("choose_landmark", target="Room 1")
    with pytest.raises(PromptError, match="no placeholder"):
        render("read_label", target="x")
    with pytest.raises(PromptError, match="unknown prompt"):
        load_prompt("nope")


def test_icons_can_be_overridden():
    text = render("choose_landmark", target="R", vlm_keypt_dict="{}", robot_icon="(red triangle)")
    assert text.startswith("You are a robot (red triangle) trying to find R.")
