"""The image data set, made as the paper made its own: pictures from the robot's eye.

About 40 images with the target and 40 without for training, and a held-out test set
from other seeds and poses with the harder cases a robot meets (far away, at the
frame's edge, half hidden).  Each image is a PNG under data/images/; manifest.jsonl
records, per image: split, label, the target's true bearing from the camera axis
(degrees, counter-clockwise positive) when it is in view, its box in the image, how
much of it is visible, the camera pose, the seed and the renderer.

    python -m classifier.dataset      # regenerate (deterministic), then commit
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np

from sim.disturbances import Disturbances
from sim.qbo import CAMERA_FAR_M, CAMERA_NEAR_M, vertical_fov_deg
from sim.robot import CAMERA_HEIGHT, CAMERA_HFOV_DEG, CAMERA_WIDTH
from sim.scenario import Box, Distractor, Pose, Scenario
from sim.world import TARGET_BANDS, TARGET_RADIUS_M, Light, World

REPO = Path(__file__).resolve().parents[1]
IMAGE_DIR = REPO / "data" / "images"
MANIFEST = IMAGE_DIR / "manifest.jsonl"
EYE_HEIGHT_M = 0.415  # the left eye above the floor (sim/urdf/qbo.urdf)
RENDERER = "pybullet ER_TINY_RENDERER"
# What each split holds: (case, label, count).  Training: the paper's ~40 + ~40.
PLAN = {
    "train": (("near", 1, 12), ("mid", 1, 12), ("far", 1, 6), ("edge", 1, 4),
              ("occluded", 1, 8), ("distractors", 0, 16), ("obstacles", 0, 12),
              ("empty", 0, 6), ("target_behind", 0, 6)),
    "test": (("near", 1, 25), ("mid", 1, 30), ("far", 1, 25), ("edge", 1, 20),
             ("occluded", 1, 20), ("distractors", 0, 45), ("obstacles", 0, 30),
             ("empty", 0, 15), ("target_behind", 0, 30)),
}
SPLIT_SEEDS = {"train": 1000, "test": 5000}  # different seeds: the test set is held out
MIN_VISIBLE_PIXELS = 30  # fewer target pixels than this is not "in view"
HALF_HIDDEN = (0.3, 0.8)  # the visible fraction an "occluded" image must have
OCCLUDER_HALF_WIDTH_M = 0.15


@dataclass
class Sample:
    file: str
    split: str
    case: str
    label: int
    bearing_deg: float | None
    distance_m: float | None
    box: list[int] | None  # x0, y0, x1, y1 of the target's striped part, unoccluded
    visible_fraction: float
    camera: dict
    seed: int
    renderer: str = RENDERER


def projection() -> list[float]:
    import pybullet as p

    fov = vertical_fov_deg(CAMERA_HFOV_DEG, CAMERA_WIDTH, CAMERA_HEIGHT)
    return p.computeProjectionMatrixFOV(fov, CAMERA_WIDTH / CAMERA_HEIGHT, CAMERA_NEAR_M,
                                        CAMERA_FAR_M)


def view_matrix(x: float, y: float, yaw_deg: float) -> list[float]:
    import pybullet as p

    yaw = math.radians(yaw_deg)
    eye = [x, y, EYE_HEIGHT_M]
    return p.computeViewMatrix(eye, [x + math.cos(yaw), y + math.sin(yaw), EYE_HEIGHT_M],
                               [0, 0, 1])


def _layout(case: str, rng: np.random.Generator):
    """Where the target and the other things stand, camera at the origin facing +x."""
    half_fov = CAMERA_HFOV_DEG / 2
    distance = {"near": (0.6, 1.4), "mid": (1.4, 2.6), "far": (2.6, 4.0), "edge": (0.9, 2.5),
                "occluded": (1.5, 3.0)}.get(case, (1.0, 3.5))
    d = rng.uniform(*distance)
    if case == "edge":  # the target at the frame's edge, part of it cut off
        bearing = rng.choice([-1, 1]) * rng.uniform(half_fov - 6, half_fov + 1.5)
    elif case == "target_behind":
        bearing = rng.uniform(100, 260)
    else:
        bearing = rng.uniform(-half_fov + 6, half_fov - 6)
    target = (d * math.cos(math.radians(bearing)), d * math.sin(math.radians(bearing)))
    obstacles, distractors = [], []
    if case == "occluded":  # a box hiding part of the target, its edge near the middle
        at = rng.uniform(0.35, 0.6) * d
        half_angle = math.atan(TARGET_RADIUS_M / d)
        edge = rng.uniform(-0.5, 0.5) * half_angle  # where the box's edge crosses the target
        side = rng.choice([-1, 1])
        shift = at * math.tan(edge) + side * OCCLUDER_HALF_WIDTH_M
        angle = math.radians(bearing)
        obstacles.append(Box(at * math.cos(angle) - shift * math.sin(angle),
                             at * math.sin(angle) + shift * math.cos(angle),
                             (0.2, 2 * OCCLUDER_HALF_WIDTH_M, rng.uniform(0.7, 0.9)), bearing))
    n_distractors = {"distractors": rng.integers(1, 4)}.get(case, rng.integers(0, 2))
    for _ in range(int(n_distractors)):
        dd, db = rng.uniform(0.8, 3.5), rng.uniform(-half_fov, half_fov)
        size = rng.uniform(0.15, 0.35)
        distractors.append(Distractor(dd * math.cos(math.radians(db)),
                                      dd * math.sin(math.radians(db)),
                                      str(rng.choice(["box", "cylinder"])),
                                      (size, size, rng.uniform(0.3, 0.7)), rng.uniform(0, 90)))
    n_obstacles = {"obstacles": rng.integers(1, 4), "empty": 0}.get(case, rng.integers(0, 2))
    for _ in range(int(n_obstacles)):
        dd, db = rng.uniform(0.7, 3.5), rng.uniform(-half_fov, half_fov)
        obstacles.append(Box(dd * math.cos(math.radians(db)), dd * math.sin(math.radians(db)),
                             (rng.uniform(0.2, 0.5), rng.uniform(0.3, 0.7), rng.uniform(0.2, 0.8)),
                             rng.uniform(0, 90)))
    if case in ("distractors", "obstacles", "empty"):
        target = (-8.0, rng.uniform(-3, 3))  # out of every picture
    return target, obstacles, distractors


def _target_mask(world: World, view, proj) -> np.ndarray:
    _, seg = world.render(view, proj, CAMERA_WIDTH, CAMERA_HEIGHT, segmentation=True)
    body = seg & ((1 << 24) - 1)
    link = (seg >> 24) - 1
    return (body == world.target) & (link >= 0) & (link < TARGET_BANDS)  # the bands only


def render_sample(split: str, case: str, label: int, index: int, seed: int) -> tuple:
    rng = np.random.default_rng([seed, index])
    target, obstacles, distractors = _layout(case, rng)
    # the camera is at the origin facing +x, with a random world pose around that
    scenario = Scenario(name="dataset", seed=seed, robot=Pose(), target=target,
                        obstacles=tuple(obstacles), distractors=tuple(distractors))
    world = World(scenario)
    world.light = Light(direction=(float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), 1.0),
                        ambient=float(rng.uniform(0.55, 0.95)),
                        diffuse=float(rng.uniform(0.3, 0.6)))
    view, proj = view_matrix(0.0, 0.0, 0.0), projection()
    image, _seg = world.render(view, proj, CAMERA_WIDTH, CAMERA_HEIGHT, segmentation=True)
    visible = _target_mask(world, view, proj)
    world.close()
    alone = World(Scenario(name="target alone", seed=seed, robot=Pose(), target=target))
    alone.light = world.light
    full = _target_mask(alone, view, proj)
    alone.close()
    image = Disturbances(seed + index, 1.0).camera(image)  # the robot's camera noise
    n_full, n_visible = int(full.sum()), int(visible.sum())
    in_view = n_visible >= MIN_VISIBLE_PIXELS
    fraction = n_visible / n_full if n_full else 0.0
    half_hidden = HALF_HIDDEN[0] <= fraction <= HALF_HIDDEN[1]
    if bool(in_view) != bool(label) or (case == "occluded" and not half_hidden):
        return None  # this draw does not show what the case asks for: the caller redraws
    box = None
    if n_full:
        ys, xs = np.nonzero(full)
        box = [int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1]
    distance = math.hypot(*target)
    bearing = math.degrees(math.atan2(target[1], target[0]))
    sample = Sample(
        file=f"{split}/{case}_{index:03d}.png", split=split, case=case, label=int(label),
        bearing_deg=round(bearing, 4) if label else None,
        distance_m=round(distance, 4) if label else None, box=box if label else None,
        visible_fraction=round(fraction, 4),
        camera={"x": 0.0, "y": 0.0, "z": EYE_HEIGHT_M, "yaw_deg": 0.0, "tilt_deg": 0.0},
        seed=seed + index)
    return sample, image


def generate(out_dir: Path = IMAGE_DIR) -> list[Sample]:
    samples = []
    for split, plan in PLAN.items():
        (out_dir / split).mkdir(parents=True, exist_ok=True)
        index = 0
        for case, label, count in plan:
            made, first_index = 0, index
            while made < count:
                index += 1
                if index - first_index > 20 * count:
                    raise RuntimeError(f"{split}/{case}: cannot draw {count} images that show "
                                       f"what the case asks for (label {label})")
                rendered = render_sample(split, case, label, index, SPLIT_SEEDS[split])
                if rendered is None:
                    continue
                sample, image = rendered
                sample.file = f"{split}/{case}_{made:03d}.png"
                cv2.imwrite(str(out_dir / sample.file), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
                samples.append(sample)
                made += 1
    with (out_dir / "manifest.jsonl").open("w", encoding="utf-8") as manifest:
        for sample in samples:
            manifest.write(json.dumps(asdict(sample)) + "\n")
    return samples


def load_manifest(split: str | None = None, image_dir: Path = IMAGE_DIR) -> list[Sample]:
    path = image_dir / "manifest.jsonl"
    if not path.exists():
        raise FileNotFoundError(f"{path}: no image manifest; make it with "
                                "`python -m classifier.dataset`")
    samples = [Sample(**json.loads(line)) for line in path.read_text().splitlines() if line]
    return [s for s in samples if split is None or s.split == split]


def load_image(sample: Sample, image_dir: Path = IMAGE_DIR) -> np.ndarray:
    bgr = cv2.imread(str(image_dir / sample.file), cv2.IMREAD_COLOR)
    if bgr is None:
        raise FileNotFoundError(f"{image_dir / sample.file}: cannot read the image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


if __name__ == "__main__":
    made = generate()
    print(f"{len(made)} images in {IMAGE_DIR}")
