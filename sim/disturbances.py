"""The paper's "input/output disturbances", seeded and scaled by one factor.

`scale = 0` is an ideal robot; `scale = 1` the default realistic level below.  Each
subsystem draws from its own random stream (spawned from the scenario's seed), so
that, say, taking one more camera image does not change how the wheels slip.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

T = TypeVar("T")

STREAMS = ("motion", "odometry", "sonar", "camera")


@dataclass(frozen=True)
class NoiseLevels:
    """The level of each disturbance at scale 1 (the default)."""

    wheel_gain_sd: float = 0.03  # per action, per wheel: speed achieved / commanded - 1
    wheel_friction_drop: float = 0.15  # per action, friction is 1.0 minus up to this: slip
    # (in-place turns scrub: at friction 0.85 a 90 deg turn by odometry is about 83 deg)
    odometry_radius_sd: float = 0.01  # per run, per wheel: radius believed / true - 1
    heading_drift_deg_per_sqrt_s: float = 0.3  # random walk of the odometry heading
    sonar_sd_m: float = 0.01  # SRF10 range noise (datasheet: about 1 cm resolution)
    sonar_dropout: float = 0.03  # probability that a reading misses its echo
    camera_sd: float = 4.0  # pixel noise, in 0-255 levels
    camera_gain_sd: float = 0.08  # per image brightness change


class Disturbances:
    """Draws the disturbances of one run."""

    def __init__(self, seed: int, scale: float, levels: NoiseLevels = NoiseLevels()):
        if scale < 0:
            raise ValueError(f"noise scale must be >= 0, not {scale}")
        self.scale = scale
        self.levels = levels
        children = np.random.SeedSequence(seed).spawn(len(STREAMS))
        self._rng = {name: np.random.default_rng(child) for name, child in zip(STREAMS, children,
                                                                                 strict=True)}
        self._noise_bank: np.ndarray | None = None
        odometry = self._rng["odometry"]
        self.odometry_radius_factors = tuple(
            1.0 + scale * levels.odometry_radius_sd * float(odometry.standard_normal())
            for _ in range(2))

    def wheel_gains(self) -> tuple[float, float]:
        """(left, right) motor gain errors for the next action."""
        motion = self._rng["motion"]
        return tuple(1.0 + self.scale * self.levels.wheel_gain_sd * float(motion.standard_normal())
                     for _ in range(2))

    def wheel_friction(self) -> float:
        """Wheel-floor friction coefficient for the next action (lower slips more)."""
        drop = min(self.scale * self.levels.wheel_friction_drop, 0.9)
        return 1.0 - drop * float(self._rng["motion"].random())

    def heading_drift_deg(self, dt_s: float) -> float:
        return self.scale * self.levels.heading_drift_deg_per_sqrt_s * np.sqrt(dt_s) * float(
            self._rng["odometry"].standard_normal())

    def read_ahead(self, stream: str, read: Callable[[], T]) -> tuple[T, dict]:
        """`read()`'s result with its draws from `stream` undone, and the stream's state
        they left: a reading made before it is asked for, which `take_ahead` makes the
        one taken (the stream then stands as if `read()` had been called then)."""
        bits = self._rng[stream].bit_generator
        before = bits.state
        try:
            value = read()
            after = bits.state
        finally:
            bits.state = before
        return value, after

    def take_ahead(self, stream: str, after: dict) -> None:
        """The reading `read_ahead` made is taken now: its draws are drawn."""
        self._rng[stream].bit_generator.state = after

    def sonar(self, true_range_m: float, max_range_m: float) -> float:
        sonar = self._rng["sonar"]
        noisy = true_range_m + self.scale * self.levels.sonar_sd_m * float(sonar.standard_normal())
        if sonar.random() < self.scale * self.levels.sonar_dropout:
            return max_range_m  # the echo was missed: no obstacle seen
        return noisy

    def camera(self, image: np.ndarray) -> np.ndarray:
        if self.scale == 0:
            return image
        camera = self._rng["camera"]
        gain = 1.0 + self.scale * self.levels.camera_gain_sd * float(camera.standard_normal())
        height, width = image.shape[:2]
        if self._noise_bank is None or self._noise_bank.shape[0] < 2 * height \
                or self._noise_bank.shape[1] < 2 * width:
            # drawing fresh noise costs 3 ms an image; a random window of a bank is free
            self._noise_bank = camera.standard_normal((2 * height, 2 * width, 3),
                                                      dtype=np.float32)
        top, left = (int(v) for v in camera.integers(0, (height, width)))
        noise = self._noise_bank[top:top + height, left:left + width]
        noisy = image.astype(np.float32) * np.float32(gain) + noise * np.float32(
            self.scale * self.levels.camera_sd)
        return np.clip(noisy, 0, 255).astype(np.uint8)
