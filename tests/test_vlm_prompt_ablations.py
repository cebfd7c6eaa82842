"""Prompt 1 for the No Map Image / No JSON ablations drops the sentences about the removed input."""

import json
import re
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

from reasonnav.perception.landmarks import DOOR, FRONTIER, Landmark, Snapshot
from reasonnav.types import Pose2D
from reasonnav.vlm.openai_backend import OpenAIBackend
from reasonnav.vlm.prompts import load_prompt, render


@pytest.fixture
def server():
    bodies: list[dict] = []

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args):
            pass

        def do_POST(self):
            bodies.append(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
            raw = json.dumps({"choices": [{"message": {"content": "Chosen landmark: [1]"}}]}).encode()
            self.send_response(200)
            self.send_header("Content-Length", str(len(raw)))
            self.end_headers()
            self.wfile.write(raw)

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/v1", bodies
    httpd.shutdown()
    httpd.server_close()


def snapshot() -> Snapshot:
    return Snapshot([Landmark("door_0", DOOR, (1.0, 0.0, 0.0), visited=True, info={"label": "3010"}),
                     Landmark("frontier_a", FRONTIER, (9.0, 0.0, 0.0))], robot=Pose2D(0.0, 0.0, 0.0))


def test_variant_wording() -> None:
    full = render("choose_landmark", target="Room 3027", vlm_keypt_dict="{}")
    no_map = render("choose_landmark_no_map", target="Room 3027", vlm_keypt_dict="{}")
    no_json = render("choose_landmark_no_json", target="Room 3027")
    assert "The map depicts" in full and "provided map and JSON" in full
    assert not re.search(r"\b(map|image)\b", no_map) and no_map.endswith("JSON:\n{}")
    assert "based on the provided JSON" in no_map
    assert not re.search(r"json|'info'", no_json, re.IGNORECASE) and "based on the provided map." in no_json
    assert "drawn hollow and grey" in no_json
    # The paper's own prompt is untouched.
    assert load_prompt("choose_landmark").count("JSON") == 3 and "The map depicts" in load_prompt("choose_landmark")


def test_backend_sends_the_wording_for_the_input_it_sends(server) -> None:
    url, bodies = server
    b = OpenAIBackend(base_url=url, model="m", api_key="k", sleep=lambda s: None)
    img = np.zeros((16, 16, 3), np.uint8)
    b.choose_landmark("Room 3027", snapshot(), img)
    b.choose_landmark("Room 3027", snapshot(), None)  # No Map Image
    b.choose_landmark("Room 3027", snapshot(), img, use_json=False)  # No JSON
    texts = [body["messages"][1]["content"][0]["text"] for body in bodies]
    parts = [len(body["messages"][1]["content"]) for body in bodies]
    assert "The map depicts" in texts[0] and parts[0] == 2
    assert "map" not in texts[1].split("JSON:")[0].replace("maps each", "") and parts[1] == 1
    assert "JSON" not in texts[2] and "Visited_a door" not in texts[2] and parts[2] == 2
