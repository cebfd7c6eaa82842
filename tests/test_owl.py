"""OWL adapter error paths: it never downloads and says clearly what is missing."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from reasonnav.perception.owl import DetectorUnavailable, OwlDetector


def test_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(DetectorUnavailable, match="does not exist"):
        OwlDetector(tmp_path / "nope")


def test_folder_without_config(tmp_path: Path) -> None:
    with pytest.raises(DetectorUnavailable, match="config.json"):
        OwlDetector(tmp_path)


def test_not_an_owl_model(tmp_path: Path) -> None:
    (tmp_path / "config.json").write_text(json.dumps({"model_type": "bert"}))
    with pytest.raises(DetectorUnavailable, match="not OWL"):
        OwlDetector(tmp_path)


@pytest.mark.skipif(importlib.util.find_spec("transformers") is not None, reason="transformers is installed")
def test_transformers_absent(tmp_path: Path) -> None:
    (tmp_path / "config.json").write_text(json.dumps({"model_type": "owlv2"}))
    with pytest.raises(DetectorUnavailable, match="reasonnav\\[owl\\]"):
        OwlDetector(tmp_path)
