"""The seed registry: which seeds serve which purpose, kept apart by construction.

A scene is made from its seed alone, so a seed *is* a data item. Training and tuning
may use only the ``train`` and ``validation`` ranges; the experiments report on the
``test`` ranges; benchmarks time scenes of their own. Ranges of one generator never
overlap (a test checks it), so no test scene can be trained on by accident.

Four generators draw from seeds: :func:`repro.scene.simulate` (and the everyday scenes
of :func:`repro.everyday.simulate_everyday`, which offset their seed by the start of
their range), the contact scenes of :func:`repro.contact.simulate_contact`, the
rounded-box training scenes of :func:`repro.data.rounded.simulate_rounded`, and the grasp
trials of :mod:`repro.sim` (object, pose and noise of one trial).
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class SeedRange:
    """Seeds ``start <= s < stop`` of one generator, for one purpose.

    Examples
    --------
    >>> TEST.seeds(3)
    [1000000, 1000001, 1000002]
    """

    name: str
    generator: str
    purpose: str                  # "train", "validation", "test" or "benchmark"
    start: int
    stop: int

    def seeds(self, n: int, offset: int = 0) -> list[int]:
        """The ``n`` seeds from ``start + offset``.

        Raises
        ------
        ValueError
            When they would leave the range (and so enter another purpose's seeds).
        """
        if n < 0 or offset < 0 or self.start + offset + n > self.stop:
            raise ValueError(f"{self.name} seeds must stay in [{self.start}, {self.stop}): "
                             f"asked for {n} from {self.start + offset}")
        return list(range(self.start + offset, self.start + offset + n))

    def __contains__(self, seed: int) -> bool:
        return self.start <= int(seed) < self.stop


TRAIN = SeedRange("training scenes", "scene", "train", 0, 50_000)
VALIDATION = SeedRange("validation scenes", "scene", "validation", 50_000, 500_000)
BENCH_SCANS = SeedRange("scan benchmark", "scene", "benchmark", 500_000, 600_000)
BENCH_SEGMENTATION = SeedRange("segmentation benchmark", "scene", "benchmark", 600_000, 700_000)
BENCH_APPROXIMATE = SeedRange("approximation benchmark", "scene", "benchmark", 700_000, 800_000)
TEST = SeedRange("test scenes", "scene", "test", 1_000_000, 2_000_000)
EVERYDAY_TEST = SeedRange("everyday-object scenes (YCB meshes)", "scene", "test", 2_000_000, 3_000_000)
CONTACT_TUNE = SeedRange("contact scenes the object split was chosen on (chapter 2)", "contact scene", "train",
                         0, 1_000_000)
CONTACT_TEST = SeedRange("contact test scenes (chapter 2)", "contact scene", "test", 3_000_000, 4_000_000)
GRASP_DEVELOPMENT = SeedRange("grasp trials the simulation was tuned on (chapter 7)", "grasp trial", "validation",
                              0, 1000)
GRASP_TRIALS = SeedRange("grasp trials of primitives (chapter 7)", "grasp trial", "test", 1000, 2000)
MESH_TRIALS = SeedRange("grasp trials of YCB meshes (chapter 8)", "grasp trial", "test", 2000, 3000)
ROUNDED_TRAIN = SeedRange("training scenes of boxes with rounded edges (chapter 8)", "rounded-box scene", "train",
                          0, 1_000_000)

REGISTRY = (TRAIN, VALIDATION, BENCH_SCANS, BENCH_SEGMENTATION, BENCH_APPROXIMATE, TEST, EVERYDAY_TEST,
            CONTACT_TUNE, CONTACT_TEST, GRASP_DEVELOPMENT, GRASP_TRIALS, MESH_TRIALS, ROUNDED_TRAIN)
"""Every range, in one place."""

TEST_SEED_BASE = TEST.start
"""First test scene seed; every training and validation seed lies below it."""

VAL_SEED_BASE = VALIDATION.start
"""First validation scene seed."""


def test_seeds(n: int = 30) -> list[int]:
    """Seeds of the paper-sized test set (30 scenes by default)."""
    return TEST.seeds(n)


def train_seeds(n: int, start: int = 0) -> list[int]:
    """``n`` training seeds from ``start``."""
    return TRAIN.seeds(n, start)


def overlaps() -> list[tuple[str, str]]:
    """Pairs of ranges of one generator that share a seed (empty: the registry is sound)."""
    out = []
    for i, a in enumerate(REGISTRY):
        for b in REGISTRY[i + 1:]:
            if a.generator == b.generator and a.start < b.stop and b.start < a.stop:
                out.append((a.name, b.name))
    return out
