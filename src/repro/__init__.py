"""Executable reproduction of Torii & Hashimoto, "Reliable Primitive Approximation for
Estimation of Robot Grasping Parameters Using 3D-DNN".

One module per pipeline stage; see ``DESIGN.md`` of the project and the book.
"""

__version__ = "0.1.0"
