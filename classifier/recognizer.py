"""The eye: is the target in this camera image, and at what bearing?

A linear support vector machine scores every window of the image pyramid
(classifier/features.py); the image shows the target when its best window scores
above zero, and the target's bearing is that window's centre (refined by the
score-weighted centre of its neighbours).  Two trainers, one detector:

- `svm`: scikit-learn's SVC with a linear kernel, which is libsvm, the paper's library;
- `opencv-svm`: OpenCV's own cv2.ml.SVM on the same features, the comparison the paper
  planned ("compare this with one implemented using OpenCV").

Both learn from the data set's training split (about 40 target and 40 other images,
as in the paper): the target's box gives positive windows, everything else negatives,
and one round of hard-negative mining adds the windows the first model got wrong.
"""

from __future__ import annotations

import io
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from classifier.dataset import IMAGE_DIR, Sample, load_image, load_manifest
from classifier.features import (
    CHANNELS,
    STRIDE,
    WINDOW_H,
    WINDOW_W,
    ScoreMap,
    bearing_deg,
    range_m,
    scan,
    score_maps,
    window_box,
    window_features,
)
from sim.files import write_atomically

REPO = Path(__file__).resolve().parents[1]
MODEL_DIR = REPO / "data" / "models"
METHODS = ("svm", "opencv-svm")
DEFAULT_CHANNELS = ("gray", "red")


@dataclass(frozen=True)
class Detection:
    present: bool
    score: float  # the best window's SVM decision value; > 0 means present
    bearing_deg: float  # from the camera axis, counter-clockwise positive (0 when absent)
    box: tuple[float, float, float, float] | None  # best window, full-image pixels
    range_m: float | None = None  # the target's distance from the window's height


class Recognizer:
    """A trained linear window model: `detect(image)` answers present/absent and bearing."""

    def __init__(self, method: str, weights: np.ndarray, bias: float, channels: tuple[str, ...]):
        self.method = method
        self.weights = np.asarray(weights, dtype=np.float32)
        self.bias = float(bias)
        self.channels = tuple(channels)

    def detect(self, image: np.ndarray) -> Detection:
        maps = score_maps(image, self.channels, self.weights, self.bias)
        best_map = max(maps, key=lambda m: float(m.scores.max()))
        row, col = np.unravel_index(int(np.argmax(best_map.scores)), best_map.scores.shape)
        score = float(best_map.scores[row, col])
        if score <= 0:
            return Detection(False, score, 0.0, None)
        x_centre = _refined_centre(best_map, int(row), int(col))
        box = window_box(best_map, int(row), int(col))
        return Detection(True, score, bearing_deg(x_centre, image.shape[1]), box,
                         range_m(box[3] - box[1], image.shape[1]))

    # ------------------------------------------------------------ persistence

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        np.savez(buffer, weights=self.weights, bias=np.float64(self.bias),
                 meta=json.dumps({"method": self.method, "channels": self.channels}))
        write_atomically(path, buffer.getvalue())

    @classmethod
    def load(cls, path: Path) -> Recognizer:
        with np.load(path, allow_pickle=False) as saved:
            meta = json.loads(str(saved["meta"]))
            return cls(meta["method"], saved["weights"], float(saved["bias"]),
                       tuple(meta["channels"]))


def _refined_centre(score_map: ScoreMap, row: int, col: int) -> float:
    """Score-weighted centre of the positive windows within two strides of the best."""
    scores = score_map.scores
    rows = slice(max(0, row - 2), row + 3)
    cols = np.arange(max(0, col - 2), min(scores.shape[1], col + 3))
    weights = np.clip(scores[rows, cols[0]:cols[-1] + 1], 0, None).sum(axis=0)
    x0 = cols * STRIDE / score_map.scale
    centres = x0 + WINDOW_W / score_map.scale / 2
    return float(np.average(centres, weights=weights))


# ---------------------------------------------------------------- training


def _positive_windows(sample: Sample, image: np.ndarray, rng: np.random.Generator,
                      copies: int) -> list[np.ndarray]:
    """Crops of the target's striped part, jittered in place and scale."""
    x0, y0, x1, y1 = sample.box
    height = (y1 - y0) * 1.1
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    pad = int(max(height, 64))
    padded = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    crops = []
    for k in range(copies):
        jitter = 1.0 if k == 0 else rng.uniform(0.9, 1.1)
        h = height * jitter
        w = h * WINDOW_W / WINDOW_H
        dx, dy = (0.0, 0.0) if k == 0 else rng.uniform(-0.1, 0.1, 2) * (w, h)
        left, top = round(cx + dx - w / 2) + pad, round(cy + dy - h / 2) + pad
        crop = padded[top:top + max(int(h), 2), left:left + max(int(w), 1)]
        crops.append(cv2.resize(crop, (WINDOW_W, WINDOW_H), interpolation=cv2.INTER_AREA))
    return crops


def _overlaps_target(boxes: np.ndarray, target_box) -> np.ndarray:
    """Windows that share at least a quarter of their area with the target's box."""
    if target_box is None:
        return np.zeros(len(boxes), dtype=bool)
    x0, y0, x1, y1 = target_box
    iw = np.clip(np.minimum(boxes[:, 2], x1) - np.maximum(boxes[:, 0], x0), 0, None)
    ih = np.clip(np.minimum(boxes[:, 3], y1) - np.maximum(boxes[:, 1], y0), 0, None)
    area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    return iw * ih > 0.25 * area


def _fit(method: str, features: np.ndarray, labels: np.ndarray, c: float,
         seed: int) -> tuple[np.ndarray, float]:
    positive_weight = float((labels == 0).sum() / max((labels == 1).sum(), 1))
    if method == "svm":
        from sklearn.svm import SVC

        model = SVC(kernel="linear", C=c, class_weight={0: 1.0, 1: positive_weight},
                    random_state=seed)
        model.fit(features, labels)
        return model.coef_.ravel().astype(np.float32), float(model.intercept_[0])
    if method == "opencv-svm":
        svm = cv2.ml.SVM_create()
        svm.setType(cv2.ml.SVM_C_SVC)
        svm.setKernel(cv2.ml.SVM_LINEAR)
        svm.setC(c)
        svm.setClassWeights(np.array([1.0, positive_weight], dtype=np.float64))
        svm.setTermCriteria((cv2.TERM_CRITERIA_MAX_ITER + cv2.TERM_CRITERIA_EPS, 20000, 1e-6))
        svm.train(features.astype(np.float32), cv2.ml.ROW_SAMPLE, labels.astype(np.int32))
        weights = svm.getSupportVectors()[0].astype(np.float32)  # linear: one compressed SV
        rho, _, _ = svm.getDecisionFunction(0)
        bias = -float(rho)
        # OpenCV's decision value is positive for its first class; make "target" positive
        if np.mean(features[labels == 1] @ weights + bias) < 0:
            weights, bias = -weights, -bias
        return weights, bias
    raise ValueError(f"unknown recogniser {method!r}; known: {', '.join(METHODS)}")


def train(method: str = "svm", channels: tuple[str, ...] = DEFAULT_CHANNELS, *, c: float = 0.01,
          seed: int = 0, samples: list[Sample] | None = None) -> Recognizer:
    """Train on the training split (deterministic for a seed)."""
    for name in channels:
        if name not in CHANNELS:
            raise ValueError(f"unknown feature channel {name!r}; known: {CHANNELS}")
    rng = np.random.default_rng(seed)
    samples = load_manifest("train") if samples is None else samples
    images = [load_image(s) for s in samples]
    positives, negatives = [], []
    for sample, image in zip(samples, images, strict=True):
        if sample.label:
            positives += [window_features(w, channels)
                          for w in _positive_windows(sample, image, rng, copies=12)]
        windows = scan(image, channels)
        free = np.flatnonzero(~_overlaps_target(windows.boxes, sample.box))
        negatives.append(windows.features[rng.choice(free, size=min(60, len(free)),
                                                     replace=False)])
    features = np.concatenate([np.array(positives), *negatives])
    labels = np.concatenate([np.ones(len(positives)), np.zeros(len(features) - len(positives))])
    weights, bias = _fit(method, features, labels, c, seed)
    # hard negatives: windows of the training images that the first model got wrong
    hard = []
    for sample, image in zip(samples, images, strict=True):
        windows = scan(image, channels)
        wrong = (windows.features @ weights + bias > -0.5) & \
            ~_overlaps_target(windows.boxes, sample.box)
        hard.append(windows.features[wrong][:200])
    features = np.concatenate([features, *hard])
    labels = np.concatenate([labels, np.zeros(len(features) - len(labels))])
    weights, bias = _fit(method, features, labels, c, seed)
    return Recognizer(method, weights, bias, channels)


def model_path(method: str) -> Path:
    return MODEL_DIR / f"{method}.npz"


def load_or_train(method: str = "svm") -> Recognizer:
    """The saved model, or (first use) one trained now from data/images and saved."""
    path = model_path(method)
    if path.exists():
        return Recognizer.load(path)
    images = len(load_manifest("train"))
    # said before it starts: a first run is otherwise silent for a quarter of a minute
    print(f"qbo: no saved {method} recogniser ({path}): training one now from the {images} "
          f"training images in {IMAGE_DIR} (about 15 s, once; later runs load it)",
          file=sys.stderr, flush=True)
    started = time.perf_counter()
    recognizer = train(method)
    recognizer.save(path)
    print(f"qbo: trained the {method} recogniser in {time.perf_counter() - started:.1f} s "
          f"(saved to {path})", file=sys.stderr, flush=True)
    return recognizer
