"""OWL-ViT / OWLv2 open-vocabulary detector through ``transformers`` (the paper's NanoOWL family).

Optional: ``pip install reasonnav[owl]``. Weights are loaded only from a local folder the user
names (``local_files_only=True``): this adapter never downloads anything. Queries are the paper's
text labels (``door``, ``person``, ``directions sign``) plus ``room label``, ``elevator`` and
``button panel``; scores are OWL's sigmoid class scores, which the paper's thresholds expect.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from reasonnav.perception.detector import LABELS, Detection, DetectorUnavailable, check_frame
from reasonnav.types import CameraFrame

__all__ = ["OwlDetector", "DetectorUnavailable"]


def _require(module: str) -> Any:
    if importlib.util.find_spec(module) is None:
        raise DetectorUnavailable(
            f"the OWL detector needs the {module!r} package, which is not installed; "
            "install the optional extra: pip install 'reasonnav[owl]'"
        )
    return importlib.import_module(module)


class OwlDetector:
    """Open-vocabulary detector on OWL-ViT or OWLv2 weights from a local folder.

    Args:
        model_path: folder holding a ``transformers`` OWL-ViT/OWLv2 checkpoint (config.json,
            weights, processor files).
        queries: text labels to query (default: all of :data:`~reasonnav.perception.detector.LABELS`).
        min_score: scores below this are not returned (the filters apply per-label thresholds).
        device: torch device, e.g. ``"cpu"`` or ``"cuda"``.

    Raises:
        DetectorUnavailable: transformers/torch missing, or the folder missing or not an OWL checkpoint.
    """

    def __init__(self, model_path: str | Path, queries: Sequence[str] = LABELS, min_score: float = 0.01,
                 device: str = "cpu") -> None:
        path = Path(model_path)
        if not path.is_dir():
            raise DetectorUnavailable(f"OWL weights folder {str(path)!r} does not exist (this adapter never "
                                      "downloads: pass a local checkpoint folder)")
        cfg_file = path / "config.json"
        if not cfg_file.is_file():
            raise DetectorUnavailable(f"{str(path)!r} has no config.json: not a transformers checkpoint folder")
        try:
            model_type = json.loads(cfg_file.read_text(encoding="utf-8")).get("model_type", "")
        except (OSError, json.JSONDecodeError) as exc:
            raise DetectorUnavailable(f"cannot read {cfg_file}: {exc}") from exc
        if model_type not in ("owlvit", "owlv2"):
            raise DetectorUnavailable(f"{str(path)!r} holds a {model_type!r} model, not OWL-ViT/OWLv2")
        if not queries:
            raise ValueError("OwlDetector needs at least one text query")
        transformers = _require("transformers")
        self._torch = _require("torch")
        names = ("Owlv2Processor", "Owlv2ForObjectDetection") if model_type == "owlv2" else (
            "OwlViTProcessor", "OwlViTForObjectDetection")
        try:
            self.processor = getattr(transformers, names[0]).from_pretrained(str(path), local_files_only=True)
            self.model = getattr(transformers, names[1]).from_pretrained(str(path), local_files_only=True)
        except (OSError, ValueError) as exc:
            raise DetectorUnavailable(f"cannot load OWL weights from {str(path)!r}: {exc}") from exc
        self.model.to(device).eval()
        self.device = device
        self.labels: tuple[str, ...] = tuple(queries)
        self.min_score = min_score

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Query every label on one frame."""
        check_frame(frame)
        torch = self._torch
        inputs = self.processor(text=[list(self.labels)], images=frame.rgb, return_tensors="pt").to(self.device)
        with torch.no_grad():
            outputs = self.model(**inputs)
        target = torch.tensor([[frame.height, frame.width]], device=self.device)
        post = getattr(self.processor, "post_process_grounded_object_detection", None)
        if post is not None:
            res = post(outputs=outputs, target_sizes=target, threshold=self.min_score)[0]
        else:
            res = self.processor.post_process_object_detection(outputs=outputs, target_sizes=target,
                                                               threshold=self.min_score)[0]
        out = []
        for box, score, idx in zip(res["boxes"].cpu().numpy(), res["scores"].cpu().numpy(),
                                   res["labels"].cpu().numpy(), strict=False):
            u0, v0, u1, v1 = np.clip(box, 0, [frame.width, frame.height, frame.width, frame.height])
            if u1 - u0 < 1 or v1 - v0 < 1:
                continue
            out.append(Detection(self.labels[int(idx)], (float(u0), float(v0), float(u1), float(v1)), float(score)))
        return out
