"""Where the book's data come from: the seed registry, the scan cache and the segment data sets.

- :mod:`repro.data.seeds`: every seed range (training, validation, test, benchmark,
  grasp trials) in one registry that keeps them apart.
- :mod:`repro.data.scans`: simulated scans by seed, cached (stage ``"scans"``).
- :mod:`repro.data.segments`: the network's training data: voxelized, labelled step-2
  segments of training scenes (stage ``"segments"``).
- :mod:`repro.data.statistics`: what the scans hold (chapter 1's tables).
"""
