"""`qbo train`: train the recognisers and report them side by side on the held-out set.

Accuracy, precision, recall, the confusion matrix, median and 95th-percentile bearing
error (degrees, over the target images recognised as such) and milliseconds per image;
printed as a table and written as JSON.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from classifier.dataset import load_image, load_manifest
from classifier.recognizer import METHODS, Recognizer, model_path, train
from sim.files import write_atomically


@dataclass
class Report:
    method: str
    channels: list[str]
    images: int
    accuracy: float
    precision: float
    recall: float
    confusion: dict[str, int]  # tp, fp, tn, fn
    bearing_error_median_deg: float
    bearing_error_p95_deg: float
    ms_per_image: float
    train_s: float
    by_case: dict[str, float]  # accuracy per case of the test set


def evaluate(recognizer: Recognizer, split: str = "test") -> dict:
    samples = load_manifest(split)
    images = [load_image(s) for s in samples]
    started = time.perf_counter()
    detections = [recognizer.detect(image) for image in images]
    ms = (time.perf_counter() - started) / len(images) * 1000
    tp = sum(1 for s, d in zip(samples, detections, strict=True) if s.label and d.present)
    fp = sum(1 for s, d in zip(samples, detections, strict=True) if not s.label and d.present)
    fn = sum(1 for s, d in zip(samples, detections, strict=True) if s.label and not d.present)
    tn = len(samples) - tp - fp - fn
    errors = [abs(d.bearing_deg - s.bearing_deg)
              for s, d in zip(samples, detections, strict=True) if s.label and d.present]
    cases: dict[str, list[bool]] = {}
    for s, d in zip(samples, detections, strict=True):
        cases.setdefault(s.case, []).append(bool(s.label) == d.present)
    return {
        "images": len(samples), "accuracy": (tp + tn) / len(samples),
        "precision": tp / (tp + fp) if tp + fp else 0.0,
        "recall": tp / (tp + fn) if tp + fn else 0.0,
        "confusion": {"tp": tp, "fp": fp, "tn": tn, "fn": fn},
        "bearing_error_median_deg": float(np.median(errors)) if errors else float("nan"),
        "bearing_error_p95_deg": float(np.percentile(errors, 95)) if errors else float("nan"),
        "ms_per_image": ms, "by_case": {k: float(np.mean(v)) for k, v in sorted(cases.items())},
        "detections": detections,
    }


def train_and_report(methods=METHODS, channel_sets=(("gray",), ("gray", "red")),
                     out: Path | None = None, seed: int = 0) -> list[Report]:
    """Train every method on every channel set; save the best set's model per method."""
    reports: list[Report] = []
    for method in methods:
        best: tuple[float, Recognizer] | None = None
        for channels in channel_sets:
            started = time.perf_counter()
            recognizer = train(method, tuple(channels), seed=seed)
            train_s = time.perf_counter() - started
            result = evaluate(recognizer)
            result.pop("detections")
            reports.append(Report(method=method, channels=list(channels), train_s=train_s,
                                  **result))
            # the choice by measurement: the training split decides, not the test set
            train_accuracy = evaluate(recognizer, "train")["accuracy"]
            if best is None or train_accuracy > best[0]:
                best = (train_accuracy, recognizer)
        best[1].save(model_path(method))
    print(format_reports(reports))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(out, json.dumps([asdict(r) for r in reports], indent=2) + "\n")
        print(f"written: {out}")
    return reports


def format_reports(reports: list[Report]) -> str:
    lines = [f"{'method':<11} {'features':<9} {'acc':>6} {'prec':>6} {'rec':>6} "
             f"{'tp/fp/tn/fn':>13} {'bearing med':>11} {'p95':>6} {'ms/img':>7} {'train s':>7}"]
    for r in reports:
        c = r.confusion
        lines.append(
            f"{r.method:<11} {'+'.join(r.channels):<9} {r.accuracy:>6.3f} {r.precision:>6.3f} "
            f"{r.recall:>6.3f} {c['tp']:>3}/{c['fp']}/{c['tn']}/{c['fn']:<3} "
            f"{r.bearing_error_median_deg:>10.2f}° {r.bearing_error_p95_deg:>5.2f}° "
            f"{r.ms_per_image:>7.2f} {r.train_s:>7.1f}")
        lines.append("            by case: " + ", ".join(f"{k} {v:.2f}"
                                                     for k, v in r.by_case.items()))
    return "\n".join(lines)
