"""The image data set, made as the paper made its own: pictures from the robot's eye.

Per target class (sim/looks.py: red, blue and green striped posts): about 40 images
with a target of that class and 40 without one (distractors of its colour, obstacles,
an empty floor, the target behind the camera) for training, the paper's numbers; and
a held-out test set from other seeds with the harder cases a robot meets (close
enough to fill the frame, far away, at the frame's edge, half hidden behind a box,
two targets in one image, one target partly hiding another).  Each image is a PNG
under data/images/; manifest.jsonl records, per image: split, case, the class the
image was made for and whether its target is in view, and for every target in view
its true bearing from the camera axis (degrees, counter-clockwise positive), distance,
box (of the banded part, unoccluded) and visible fraction; the camera pose, the seed
and the renderer.  `python -m classifier.dataset` regenerates it (deterministic).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from sim.disturbances import Disturbances
from sim.looks import TARGET_NAMES
from sim.qbo import CAMERA_FAR_M, CAMERA_NEAR_M, vertical_fov_deg
from sim.robot import CAMERA_HEIGHT, CAMERA_HFOV_DEG, CAMERA_WIDTH
from sim.scenario import Box, Distractor, Pose, Scenario, Target
from sim.world import TARGET_BANDS, TARGET_RADIUS_M, Light, World

REPO = Path(__file__).resolve().parents[1]
IMAGE_DIR = REPO / "data" / "images"
MANIFEST = IMAGE_DIR / "manifest.jsonl"
EYE_HEIGHT_M = 0.415  # the left eye above the floor (sim/urdf/qbo.urdf)
RENDERER = "pybullet ER_TINY_RENDERER"
# What each split holds per class: (case, label, count); label 1: the class's target
# is in view.  Training: the paper's ~40 + ~40, per class.
PLAN = {
    "train": (("close", 1, 4), ("near", 1, 10), ("mid", 1, 10), ("far", 1, 6), ("edge", 1, 4),
              ("occluded", 1, 6), ("pair", 1, 4), ("distractors", 0, 16), ("obstacles", 0, 12),
              ("empty", 0, 4), ("target_behind", 0, 8)),
    "test": (("close", 1, 10), ("near", 1, 15), ("mid", 1, 15), ("far", 1, 15), ("edge", 1, 12),
             ("occluded", 1, 12), ("pair", 1, 12), ("hiding", 1, 12), ("distractors", 0, 25),
             ("obstacles", 0, 15), ("empty", 0, 5), ("target_behind", 0, 15)),
}
SPLIT_SEEDS = {"train": 1000, "test": 5000}  # different seeds: the test set is held out
MIN_VISIBLE_PIXELS = 30  # fewer target pixels than this is not "in view"
HALF_HIDDEN = (0.3, 0.8)  # the visible fraction a half-hidden target must have
OCCLUDER_HALF_WIDTH_M = 0.15


@dataclass
class Seen:
    """A target in view in one image."""

    name: str
    bearing_deg: float
    distance_m: float
    box: list[int]  # x0, y0, x1, y1 of its banded part unoccluded, within the frame
    visible_fraction: float


@dataclass
class Sample:
    file: str
    split: str
    case: str
    cls: str  # the class the image was made for
    label: int  # 1: a target of class `cls` is in view
    camera: dict
    seed: int
    targets: list[Seen] = field(default_factory=list)  # every target in view
    renderer: str = RENDERER

    def seen(self, name: str) -> Seen | None:
        """The target `name` if it is in view."""
        return next((t for t in self.targets if t.name == name), None)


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


def _polar(d: float, bearing_deg: float) -> tuple[float, float]:
    return d * math.cos(math.radians(bearing_deg)), d * math.sin(math.radians(bearing_deg))


def _layout(case: str, cls: str, rng: np.random.Generator):
    """The targets and the other things, camera at the origin facing +x."""
    half_fov = CAMERA_HFOV_DEG / 2
    others = [name for name in TARGET_NAMES if name != cls]
    # close: as near as a robot's eyes come within the 0.5 m reach (0.1 m ahead of it)
    distance = {"close": (0.35, 0.6), "near": (0.6, 1.4), "mid": (1.4, 2.6),
                "far": (2.6, 4.0), "edge": (0.9, 2.5), "occluded": (1.5, 3.0),
                "hiding": (1.8, 3.2)}.get(case, (1.0, 3.5))
    d = rng.uniform(*distance)
    if case == "edge":  # the target at the frame's edge, part of it cut off
        bearing = rng.choice([-1, 1]) * rng.uniform(half_fov - 6, half_fov + 1.5)
    elif case == "target_behind":
        bearing = rng.uniform(100, 260)
    else:
        bearing = rng.uniform(-half_fov + 6, half_fov - 6)
    targets = [Target(cls, *_polar(d, bearing))]
    obstacles, distractors = [], []
    if case in ("occluded", "hiding"):  # something in front, its edge across the target
        at = rng.uniform(0.35, 0.6) * d
        half_angle = math.atan(TARGET_RADIUS_M / d)
        edge = rng.uniform(-0.5, 0.5) * half_angle  # where its edge crosses the target
        side = rng.choice([-1, 1])
        half_width = OCCLUDER_HALF_WIDTH_M if case == "occluded" else TARGET_RADIUS_M
        shift = at * math.tan(edge) + side * half_width
        angle = math.radians(bearing)
        x = at * math.cos(angle) - shift * math.sin(angle)
        y = at * math.sin(angle) + shift * math.cos(angle)
        if case == "occluded":
            obstacles.append(Box(x, y, (0.2, 2 * OCCLUDER_HALF_WIDTH_M, rng.uniform(0.7, 0.9)),
                                 bearing))
        else:  # another target, nearer, partly hiding this one
            targets.append(Target(str(rng.choice(others)), x, y))
    if case == "pair":  # another target, apart from this one, both in full view
        for _ in range(50):
            other_bearing = rng.uniform(-half_fov + 6, half_fov - 6)
            if abs(other_bearing - bearing) > 12:
                break
        targets.append(Target(str(rng.choice(others)), *_polar(rng.uniform(1.0, 3.5),
                                                                other_bearing)))
    n_distractors = {"distractors": rng.integers(1, 4)}.get(case, rng.integers(0, 2))
    for k in range(int(n_distractors)):
        dd, db = rng.uniform(0.8, 3.5), rng.uniform(-half_fov, half_fov)
        size = rng.uniform(0.15, 0.35)
        # the class's colour first: distractors are what a class must not be taken for
        colour = cls if k == 0 else str(rng.choice(TARGET_NAMES))
        distractors.append(Distractor(*_polar(dd, db), str(rng.choice(["box", "cylinder"])),
                                      (size, size, rng.uniform(0.3, 0.7)), rng.uniform(0, 90),
                                      colour))
    n_obstacles = {"obstacles": rng.integers(1, 4), "empty": 0}.get(case, rng.integers(0, 2))
    for _ in range(int(n_obstacles)):
        dd, db = rng.uniform(0.7, 3.5), rng.uniform(-half_fov, half_fov)
        obstacles.append(Box(*_polar(dd, db),
                             (rng.uniform(0.2, 0.5), rng.uniform(0.3, 0.7), rng.uniform(0.2, 0.8)),
                             rng.uniform(0, 90)))
    if case in ("distractors", "obstacles", "empty"):
        targets = [Target(cls, -8.0, rng.uniform(-3, 3))]  # out of every picture
    return targets, obstacles, distractors


def _target_masks(world: World, view, proj) -> dict[str, np.ndarray]:
    """Per target, its banded part's pixels in the image."""
    _, seg = world.render(view, proj, CAMERA_WIDTH, CAMERA_HEIGHT, segmentation=True)
    body = seg & ((1 << 24) - 1)
    link = (seg >> 24) - 1
    bands = (link >= 0) & (link < TARGET_BANDS)
    return {name: (body == target) & bands for name, target in world.targets.items()}


def render_sample(split: str, case: str, cls: str, label: int, index: int,
                  seed: int) -> tuple | None:
    rng = np.random.default_rng([seed, TARGET_NAMES.index(cls), index])
    targets, obstacles, distractors = _layout(case, cls, rng)
    # the camera is at the origin facing +x
    scenario = Scenario(name="dataset", seed=seed, robot=Pose(), targets=tuple(targets),
                        obstacles=tuple(obstacles), distractors=tuple(distractors))
    light = Light(direction=(float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), 1.0),
                  ambient=float(rng.uniform(0.55, 0.95)), diffuse=float(rng.uniform(0.3, 0.6)))
    view, proj = view_matrix(0.0, 0.0, 0.0), projection()
    world = World(scenario)
    world.light = light
    image, _seg = world.render(view, proj, CAMERA_WIDTH, CAMERA_HEIGHT)
    visible = _target_masks(world, view, proj)
    world.close()
    seen: list[Seen] = []
    for target in targets:
        alone = World(Scenario(name="target alone", seed=seed, robot=Pose(), targets=(target,)))
        alone.light = light
        full = _target_masks(alone, view, proj)[target.name]
        alone.close()
        n_full, n_visible = int(full.sum()), int(visible[target.name].sum())
        fraction = n_visible / n_full if n_full else 0.0
        if target.name == cls and case in ("occluded", "hiding") \
                and not HALF_HIDDEN[0] <= fraction <= HALF_HIDDEN[1]:
            return None  # this draw does not show what the case asks for: the caller redraws
        if n_visible < MIN_VISIBLE_PIXELS:
            continue
        if target.name != cls and case == "pair" and fraction < 0.9:
            return None  # the pair's other target must be in full view
        ys, xs = np.nonzero(full)
        seen.append(Seen(target.name,
                         round(math.degrees(math.atan2(target.y, target.x)), 4),
                         round(math.hypot(target.x, target.y), 4),
                         [int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1],
                         round(fraction, 4)))
    if bool(any(t.name == cls for t in seen)) != bool(label):
        return None
    image = Disturbances(seed + index, 1.0).camera(image)  # the robot's camera noise
    sample = Sample(
        file="", split=split, case=case, cls=cls, label=int(label),
        camera={"x": 0.0, "y": 0.0, "z": EYE_HEIGHT_M, "yaw_deg": 0.0, "tilt_deg": 0.0},
        seed=seed + index, targets=seen)
    return sample, image


def generate(out_dir: Path = IMAGE_DIR) -> list[Sample]:
    samples = []
    for split, plan in PLAN.items():
        for old in (out_dir / split).glob("*.png"):
            old.unlink()
        (out_dir / split).mkdir(parents=True, exist_ok=True)
        for cls in TARGET_NAMES:
            index = 0
            for case, label, count in plan:
                made, first_index = 0, index
                while made < count:
                    index += 1
                    if index - first_index > 20 * count:
                        raise RuntimeError(f"{split}/{cls}/{case}: cannot draw {count} images "
                                           f"that show what the case asks for (label {label})")
                    rendered = render_sample(split, case, cls, label, index, SPLIT_SEEDS[split])
                    if rendered is None:
                        continue
                    sample, image = rendered
                    sample.file = f"{split}/{cls}_{case}_{made:03d}.png"
                    cv2.imwrite(str(out_dir / sample.file),
                                cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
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
    samples = []
    for line in path.read_text().splitlines():
        if line:
            fields = json.loads(line)
            fields["targets"] = [Seen(**t) for t in fields["targets"]]
            samples.append(Sample(**fields))
    return [s for s in samples if split is None or s.split == split]


def load_image(sample: Sample, image_dir: Path = IMAGE_DIR) -> np.ndarray:
    bgr = cv2.imread(str(image_dir / sample.file), cv2.IMREAD_COLOR)
    if bgr is None:
        raise FileNotFoundError(f"{image_dir / sample.file}: cannot read the image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


if __name__ == "__main__":
    made = generate()
    print(f"{len(made)} images in {IMAGE_DIR}")
