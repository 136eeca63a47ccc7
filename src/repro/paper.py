"""Every number and setting we quote from the paper, in one place.

Torii & Hashimoto, "Reliable Primitive Approximation for Estimation of Robot Grasping
Parameters Using 3D-DNN" (text in the project's ``shared/paper/``). The figures and
experiments import their reference values from here, so the paper is typed once; each
value names the section or figure it comes from.
"""

from __future__ import annotations

FIG7_SURFACE_PRIMITIVE = {"proposed": 0.856, "RANSAC": 0.577}
"""Figure 7 / Sec. 4.2: surface primitives approximated right (proposed 85.6 %, RANSAC 57.7 %)."""

FIG8_OBJECT_PRIMITIVE = {"proposed": 0.947, "end-to-end 3D ShapeNets": 0.880}
"""Figure 8 / Sec. 4.2: object primitives right (proposed 94.7 %, 3D ShapeNets 88.0 %, 6.7 points less)."""

FIG11_GRASP_SUCCESS = {"hexahedron": 0.933, "cylinder": 0.833, "sphere": 0.800}
"""Figure 11 / Sec. 4.3: grasp success per object primitive (30 scenes each)."""

GRASP_SUCCESS_OVERALL = 0.856
"""Abstract and Sec. 5: the grasp success over all primitives (85.6 %)."""

N_TEST_SCENES = 30
"""Sec. 4.1: 30 tests ..."""

N_OBJECTS_PER_SCENE = 10
"""... of 10 objects each."""

SIZE_RANGE_M = ((0.10, 0.05, 0.10), (0.25, 0.17, 0.31))
"""Sec. 4.1: object sizes from 10 x 5 x 10 to 25 x 17 x 31 cm (width x height x depth), in metres."""

VOXEL_GRID = 30
"""Sec. 3.3: the 3D-DNN sees N = 30 voxels a side."""

N_GRASP_TRIALS_PER_PRIMITIVE = 30
"""Figure 11: thirty scenes for each object primitive."""
