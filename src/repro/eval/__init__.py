"""Scoring written once: object matching, rates with Wilson intervals, segmentation scores.

- :mod:`repro.eval.matching`: which estimate belongs to which true object.
- :mod:`repro.eval.rates`: rates with 95 % Wilson intervals, confusion matrices, paired tests.
- :mod:`repro.eval.segmentation`: the segmentation against ground truth (chapter 2).
"""
