"""Baselines the paper compares with (Figures 7 and 8), behind the same seams as the method."""
