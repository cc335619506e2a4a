"""`qbo train`: train the recognisers and report them side by side on the held-out set.

Per class (the images made for it: its target in view, or distractors of its colour
and no target of it): accuracy, precision and recall of "is a target of this class
here?", median and 95th-percentile bearing error (degrees, over its targets found),
median range error; over every image and every target in view, the confusion matrix
of true class against what the eye called it (`none`: not found; a row `none` counts
what was called a target where there is none); milliseconds per image for one class
(`detect`, what a mission's `looking_Qbo` asks) and for all classes (`detect_all`).
Printed as a table and written as JSON.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from classifier.dataset import Sample, Seen, load_image, load_manifest
from classifier.recognizer import CLASSES, METHODS, NONE, Detection, Recognizer, model_path, train
from sim.host.files import write_atomically
from sim.host.machine import describe_machine
from sim.looks import TARGET_NAMES


@dataclass
class ClassReport:
    images: int
    accuracy: float
    precision: float
    recall: float
    bearing_error_median_deg: float
    bearing_error_p95_deg: float
    range_error_median: float  # |estimated - true| / true
    by_case: dict[str, float]  # accuracy per case


@dataclass
class Report:
    method: str
    images: int
    classes: dict[str, ClassReport]
    confusion: dict[str, dict[str, int]]  # true class -> called -> count
    confusion_between_targets: float  # targets called another target's class / targets
    ms_per_image_one_class: float
    ms_per_image_all_classes: float
    train_s: float


def _framed(detection: Detection, seen: Seen) -> bool:
    """The detection's window stands on this target (its centre within the box's width,
    a quarter of it to spare a side)."""
    if not detection.present:
        return False
    x0, _, x1, _ = seen.box
    margin = (x1 - x0) / 4
    centre = (detection.box[0] + detection.box[2]) / 2
    return x0 - margin <= centre <= x1 + margin


def confusion_matrix(samples: list[Sample], answers: list[dict[str, Detection]]) -> dict:
    matrix = {truth: dict.fromkeys(CLASSES, 0) for truth in CLASSES}
    for sample, answer in zip(samples, answers, strict=True):
        explained = set()
        for seen in sample.targets:
            called = [name for name, d in answer.items() if _framed(d, seen)]
            # the target's own class first: it was found, whatever else framed it too
            call = seen.name if seen.name in called else (called[0] if called else NONE)
            matrix[seen.name][call] += 1
            explained.update(called)
        for name, detection in answer.items():
            if detection.present and name not in explained:
                matrix[NONE][name] += 1
        if not sample.targets and not any(d.present for d in answer.values()):
            matrix[NONE][NONE] += 1
    return matrix


def class_report(name: str, samples: list[Sample], answers: list[Detection]) -> ClassReport:
    truth = [s.seen(name) is not None for s in samples]
    called = [a.present for a in answers]
    tp = sum(t and c for t, c in zip(truth, called, strict=True))
    fp = sum(c and not t for t, c in zip(truth, called, strict=True))
    fn = sum(t and not c for t, c in zip(truth, called, strict=True))
    bearing, distance = [], []
    for sample, answer in zip(samples, answers, strict=True):
        seen = sample.seen(name)
        if seen is not None and answer.present:
            bearing.append(abs(answer.bearing_deg - seen.bearing_deg))
            distance.append(abs(answer.range_m - seen.distance_m) / seen.distance_m)
    cases: dict[str, list[bool]] = {}
    for sample, t, c in zip(samples, truth, called, strict=True):
        cases.setdefault(sample.case, []).append(t == c)
    nan = float("nan")
    return ClassReport(
        images=len(samples), accuracy=float(np.mean([t == c for t, c in
                                                     zip(truth, called, strict=True)])),
        precision=tp / (tp + fp) if tp + fp else 0.0, recall=tp / (tp + fn) if tp + fn else 0.0,
        bearing_error_median_deg=float(np.median(bearing)) if bearing else nan,
        bearing_error_p95_deg=float(np.percentile(bearing, 95)) if bearing else nan,
        range_error_median=float(np.median(distance)) if distance else nan,
        by_case={k: float(np.mean(v)) for k, v in sorted(cases.items())})


def evaluate(recognizer: Recognizer, split: str = "test", *, method: str = "",
             train_s: float = 0.0) -> Report:
    samples = load_manifest(split)
    images = [load_image(s) for s in samples]
    started = time.perf_counter()
    answers = [recognizer.detect_all(image) for image in images]
    ms_all = (time.perf_counter() - started) / len(images) * 1000
    started = time.perf_counter()
    single = [recognizer.detect(image, s.cls) for s, image in zip(samples, images, strict=True)]
    ms_one = (time.perf_counter() - started) / len(images) * 1000
    classes = {}
    for name in TARGET_NAMES:
        group = [i for i, s in enumerate(samples) if s.cls == name]
        classes[name] = class_report(name, [samples[i] for i in group],
                                     [single[i] for i in group])
    matrix = confusion_matrix(samples, answers)
    targets = sum(sum(matrix[name].values()) for name in TARGET_NAMES)
    crossed = sum(matrix[a][b] for a in TARGET_NAMES for b in TARGET_NAMES if a != b)
    return Report(method=method or recognizer.method, images=len(samples), classes=classes,
                  confusion=matrix, confusion_between_targets=crossed / targets if targets else 0.0,
                  ms_per_image_one_class=ms_one, ms_per_image_all_classes=ms_all,
                  train_s=train_s)


def train_and_report(methods=METHODS, out: Path | None = None, seed: int = 0) -> list[Report]:
    """Train every method, save its model, report it on the held-out split."""
    reports: list[Report] = []
    for method in methods:
        started = time.perf_counter()
        recognizer = train(method, seed=seed)
        train_s = time.perf_counter() - started
        recognizer.save(model_path(method))
        reports.append(evaluate(recognizer, train_s=train_s))
    print(format_reports(reports))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        record = {"date": datetime.now(UTC).isoformat(timespec="seconds"),
                  "machine": describe_machine(), "reports": [asdict(r) for r in reports]}
        write_atomically(out, json.dumps(record, indent=2) + "\n")
        print(f"written: {out}")
    return reports


def format_reports(reports: list[Report]) -> str:
    lines = []
    for r in reports:
        lines.append(f"{r.method}: {r.images} held-out images, {r.ms_per_image_one_class:.2f} "
                     f"ms/image for one class, {r.ms_per_image_all_classes:.2f} for all; "
                     f"trained in {r.train_s:.1f} s")
        lines.append(f"  {'class':<6} {'images':>6} {'acc':>6} {'prec':>6} {'rec':>6} "
                     f"{'bearing med':>11} {'p95':>6} {'range err':>9}")
        for name, c in r.classes.items():
            lines.append(f"  {name:<6} {c.images:>6} {c.accuracy:>6.3f} {c.precision:>6.3f} "
                         f"{c.recall:>6.3f} {c.bearing_error_median_deg:>10.2f}° "
                         f"{c.bearing_error_p95_deg:>5.2f}° {c.range_error_median:>8.1%}")
            lines.append("         by case: " + ", ".join(f"{k} {v:.2f}"
                                                         for k, v in c.by_case.items()))
        lines.append("  confusion (rows: truth, columns: called): " + " ".join(
            f"{name:>6}" for name in CLASSES))
        for truth, row in r.confusion.items():
            lines.append(f"  {truth:>42} " + " ".join(f"{row[name]:>6}" for name in CLASSES))
        lines.append(f"  targets called another target's class: "
                     f"{r.confusion_between_targets:.1%}")
    return "\n".join(lines)
