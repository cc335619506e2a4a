"""The eye: is a target of a class in this camera image, and at what bearing?

Colour proposals say where a striped post could be (classifier/features.py); a
multi-class linear support vector machine decides, for each proposal's windows, whether
it is one and of which class: `none`, or a target's name (sim/looks.py).  Multi-class is
one-vs-one, as libsvm does it (a vote per pair of classes; ties: the first).  Two
trainers, one detector: `svm`, scikit-learn's SVC with a linear kernel (libsvm, the
paper's library), and `opencv-svm`, OpenCV's cv2.ml.SVM on the same features (the
comparison the paper planned).  Both learn from the data set's training split (per class
about 40 target images and 40 others, as in the paper).  `detect(image, target)` answers
for one class, from that colour's proposals only (what `looking_Qbo` asks in a mission);
`detect_all(image)` for every class.
"""

from __future__ import annotations

import io
import json
import sys
import time
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import cv2
import numpy as np

from classifier.dataset import IMAGE_DIR, Sample, load_image, load_manifest
from classifier.features import (
    WINDOW_H,
    WINDOW_W,
    Proposal,
    bearing_deg,
    features_of,
    proposal_windows,
    proposals,
    range_m,
)
from sim.host.files import write_atomically
from sim.looks import TARGET_NAMES

REPO = Path(__file__).resolve().parents[1]
MODEL_DIR = REPO / "data" / "models"
METHODS = ("svm", "opencv-svm")
NONE = "none"
CLASSES = (NONE, *TARGET_NAMES)


@dataclass(frozen=True)
class Detection:
    present: bool
    score: float  # the smallest of the winning class's pairwise decision values (> 0)
    bearing_deg: float  # from the camera axis, counter-clockwise positive (0 when absent)
    box: tuple[float, float, float, float] | None  # the window classified, full-image pixels
    range_m: float | None = None  # the target's distance from the window's height


ABSENT = Detection(False, 0.0, 0.0, None)


class Recognizer:
    """A trained one-vs-one linear model over `classes`; `pairs[k] = (i, j)`: decision
    function k is `features @ weights[k] + biases[k]`, a vote for class i when > 0,
    for class j otherwise."""

    def __init__(self, method: str, classes: tuple[str, ...], weights: np.ndarray,
                 biases: np.ndarray):
        self.method = method
        self.classes = tuple(classes)
        self.pairs = list(combinations(range(len(self.classes)), 2))
        self.weights = np.asarray(weights, dtype=np.float32)
        self.biases = np.asarray(biases, dtype=np.float32)
        if self.weights.shape[0] != len(self.pairs) or self.biases.shape != (len(self.pairs),):
            raise ValueError(f"a {len(self.classes)}-class one-vs-one model has "
                             f"{len(self.pairs)} decision functions, not {self.weights.shape[0]}")

    def classify(self, features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per row of features: the class index by votes, and its score (the smallest
        decision value among the winner's pairs, signed so that > 0 is for it)."""
        decisions = features @ self.weights.T + self.biases  # n x pairs
        n_classes = len(self.classes)
        votes = np.zeros((len(features), n_classes), dtype=np.int32)
        for k, (i, j) in enumerate(self.pairs):
            votes[:, i] += decisions[:, k] > 0
            votes[:, j] += decisions[:, k] <= 0
        winner = np.argmax(votes, axis=1)  # ties: the first, as libsvm
        score = np.full(len(features), np.inf, dtype=np.float32)
        for k, (i, j) in enumerate(self.pairs):
            score = np.where(winner == i, np.minimum(score, decisions[:, k]), score)
            score = np.where(winner == j, np.minimum(score, -decisions[:, k]), score)
        return winner, score

    def detect(self, image: np.ndarray, target: str = TARGET_NAMES[0]) -> Detection:
        """Is a target of class `target` in the image (its colour's proposals only)?"""
        if target not in self.classes[1:]:
            raise ValueError(f"the eye knows no target {target!r}; it knows "
                             f"{', '.join(self.classes[1:])}")
        return self._best(image, proposals(image, (target,)))[target]

    def detect_all(self, image: np.ndarray) -> dict[str, Detection]:
        """Every class's answer for one image."""
        return self._best(image, proposals(image, self.classes[1:]))

    def _best(self, image: np.ndarray, found: list[Proposal]) -> dict[str, Detection]:
        best = {name: ABSENT for name in self.classes[1:]}
        if not found:
            return best
        owners, boxes = [], []
        for proposal in found:
            for box in proposal_windows(proposal):
                owners.append(proposal)
                boxes.append(box)
        winner, score = self.classify(features_of(image, boxes))
        width = image.shape[1]
        for k, (proposal, box) in enumerate(zip(owners, boxes, strict=True)):
            name = self.classes[winner[k]]
            # a window counts for the class of its proposal's colour only
            if name != proposal.colour or score[k] <= best[name].score:
                continue
            best[name] = Detection(True, float(score[k]), bearing_deg(proposal.centre_x, width),
                                   box, range_m(box[3] - box[1], width))
        return best

    # ------------------------------------------------------------ persistence

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        np.savez(buffer, weights=self.weights, biases=self.biases,
                 meta=json.dumps({"method": self.method, "classes": self.classes}))
        write_atomically(path, buffer.getvalue())

    @classmethod
    def load(cls, path: Path) -> Recognizer:
        with np.load(path, allow_pickle=False) as saved:
            meta = json.loads(str(saved["meta"]))
            if "classes" not in meta:
                raise ValueError(f"{path}: a model from before the multi-class eye; delete it "
                                 "and it is trained again on first use")
            return cls(meta["method"], tuple(meta["classes"]), saved["weights"],
                       saved["biases"])


# ---------------------------------------------------------------- training


def _jittered_boxes(box, rng: np.random.Generator, copies: int) -> list[tuple]:
    """Windows on a target's banded part, jittered in place and scale (the first exact)."""
    x0, y0, x1, y1 = box
    height = y1 - y0
    cx, bottom = (x0 + x1) / 2, y1
    boxes = []
    for k in range(copies):
        h = height * (1.0 if k == 0 else rng.uniform(0.9, 1.1))
        w = h * WINDOW_W / WINDOW_H
        dx, dy = (0.0, 0.0) if k == 0 else rng.uniform(-0.08, 0.08, 2) * (w, h)
        boxes.append((cx + dx - w / 2, bottom + dy - h, cx + dx + w / 2, bottom + dy))
    return boxes


def _label(box, sample: Sample) -> str | None:
    """A window's class: a target it frames (half of the window on the target's box and
    a third of that box in the window), `none` when it touches no target, else None
    (neither: left out of training)."""
    x0, y0, x1, y1 = box
    area = (x1 - x0) * (y1 - y0)
    touched = False
    for seen in sample.targets:
        tx0, ty0, tx1, ty1 = seen.box
        inter = max(0.0, min(x1, tx1) - max(x0, tx0)) * max(0.0, min(y1, ty1) - max(y0, ty0))
        if inter > 0.5 * area and inter > 0.33 * (tx1 - tx0) * (ty1 - ty0):
            return seen.name
        touched = touched or inter > 0.1 * area
    return None if touched else NONE


def training_set(samples: list[Sample], seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Features and class indices of the training windows (deterministic for a seed)."""
    rng = np.random.default_rng(seed)
    features, labels = [], []
    for sample in samples:
        image = load_image(sample)
        height, width = image.shape[:2]
        boxes, names = [], []
        for seen in sample.targets:
            if seen.visible_fraction >= 0.3:
                for box in _jittered_boxes(seen.box, rng, copies=8):
                    boxes.append(box)
                    names.append(seen.name)
        for proposal in proposals(image):
            for box in proposal_windows(proposal):
                boxes.append(box)
                names.append(_label(box, sample))
        for _ in range(12):  # anywhere: what a proposal on something else may frame
            h = rng.uniform(16, 160)
            x, y = rng.uniform(0, width - h / 2), rng.uniform(0, height - h)
            box = (x, y, x + h / 2, y + h)
            boxes.append(box)
            names.append(_label(box, sample))
        kept = [(box, name) for box, name in zip(boxes, names, strict=True) if name is not None]
        features.append(features_of(image, [box for box, _ in kept]))
        labels += [CLASSES.index(name) for _, name in kept]
    return np.concatenate(features), np.asarray(labels, dtype=np.int32)


def _fit(method: str, features: np.ndarray, labels: np.ndarray, c: float,
         seed: int) -> Recognizer:
    if method == "svm":
        from sklearn.svm import SVC

        model = SVC(kernel="linear", C=c, class_weight="balanced", decision_function_shape="ovo",
                    random_state=seed)
        model.fit(features, labels)
        if list(model.classes_) != list(range(len(CLASSES))):
            raise ValueError(f"the training windows hold classes {list(model.classes_)}, "
                             f"not every one of {CLASSES}")
        # libsvm's pair (i, j) decision value is > 0 for i; scikit-learn's coef_ rows are
        # the same pairs in the same order (checked against model.predict in tests)
        return Recognizer(method, CLASSES, model.coef_, model.intercept_)
    if method == "opencv-svm":
        counts = np.bincount(labels, minlength=len(CLASSES))
        svm = cv2.ml.SVM_create()
        svm.setType(cv2.ml.SVM_C_SVC)
        svm.setKernel(cv2.ml.SVM_LINEAR)
        svm.setC(c)
        svm.setClassWeights((counts.sum() / (len(CLASSES) * counts)).astype(np.float64))
        svm.setTermCriteria((cv2.TERM_CRITERIA_MAX_ITER + cv2.TERM_CRITERIA_EPS, 20000, 1e-6))
        svm.train(features.astype(np.float32), cv2.ml.ROW_SAMPLE, labels)
        vectors = svm.getSupportVectors()  # linear: one compressed vector per pair
        weights, biases = [], []
        for k in range(len(vectors)):
            rho, alpha, index = svm.getDecisionFunction(k)
            weights.append(float(alpha.ravel()[0]) * vectors[int(index.ravel()[0])])
            biases.append(-rho)
        # OpenCV's pair (i, j) votes for i when its value is > 0, as libsvm
        return Recognizer(method, CLASSES, np.array(weights), np.array(biases))
    raise ValueError(f"unknown recogniser {method!r}; known: {', '.join(METHODS)}")


def train(method: str = "svm", *, c: float = 0.01, seed: int = 0,
          samples: list[Sample] | None = None) -> Recognizer:
    """Train on the training split (deterministic for a seed)."""
    samples = load_manifest("train") if samples is None else samples
    features, labels = training_set(samples, seed)
    return _fit(method, features, labels, c, seed)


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
