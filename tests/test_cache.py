import json

import pytest

from reasonnav.vlm.base import BackendError
from reasonnav.vlm.cache import ResponseCache, request_key


def test_key_depends_on_model_and_messages():
    m = [
        {
            "role": "user",
            "content": [{"type": "text", "text": "hi"}, {"type": "image_url", "image_url": {"url": "sha256:ab"}}],
        }
    ]
    assert request_key("a", m) == request_key("a", json.loads(json.dumps(m)))
    assert request_key("a", m) != request_key("b", m)
    assert len(request_key("a", m)) == 64


def test_record_appends_jsonl_and_replay_serves_in_order(tmp_path):
    path = tmp_path / "sub" / "c.jsonl"
    rec = ResponseCache(path, "record")
    rec.store("k1", "m", "first", {"prompt_tokens": 3})
    rec.store("k1", "m", "second", None)
    rec.store("k2", "m", "other", None)
    lines = path.read_text().splitlines()
    assert len(lines) == 3 and json.loads(lines[0])["text"] == "first"
    rep = ResponseCache(path, "replay")
    assert len(rep) == 3
    assert rep.lookup("k1")["text"] == "first"
    assert rep.lookup("k1")["text"] == "second"
    assert rep.lookup("k1")["text"] == "second"  # repeats the last
    assert rep.lookup("k2")["usage"] == {}
    with pytest.raises(BackendError, match="was not recorded"):
        rep.lookup("nope")


def test_replay_does_not_store_and_errors_are_clear(tmp_path):
    with pytest.raises(BackendError, match="does not exist"):
        ResponseCache(tmp_path / "missing.jsonl", "replay")
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"key": "a", "text": "x"}\nnot json\n')
    with pytest.raises(BackendError, match="line 2"):
        ResponseCache(bad, "replay")
    with pytest.raises(ValueError, match="mode"):
        ResponseCache(bad, "write")
    off = ResponseCache(tmp_path / "off.jsonl", "off")
    off.store("k", "m", "t", None)
    assert not (tmp_path / "off.jsonl").exists()
