"""Surface and object primitives and the paper's Figure 1 relation between them.

The paper (Sec. 2.1) approximates every object by one of three *object primitives*
(hexahedron, cylinder, sphere). From a single view one sees *surface primitives*:
rectangles, disks, cylindrical surfaces and spherical caps. Figure 1 of the paper says
which surface primitives make up which object primitive; :data:`OBJECT_OF_SURFACE` is
that table, read in the direction the method uses it (surface -> object).

The integer values are the ones stored in scan files (``surface_primitive`` and
``object_primitive`` arrays); ``-1`` means "none".
"""

from __future__ import annotations

import enum

NONE = -1
"""Label value for pixels without an object / surface (support, background, invalid)."""


class SurfacePrimitive(enum.IntEnum):
    """The four surface primitives of the paper (Sec. 2.1)."""

    RECTANGLE = 0
    DISK = 1
    CYLINDRICAL_SURFACE = 2
    SPHERICAL_CAP = 3

    @property
    def label(self) -> str:
        """Human-readable name, e.g. ``"cylindrical surface"``."""
        return self.name.lower().replace("_", " ")


class ObjectPrimitive(enum.IntEnum):
    """The three object primitives of the paper (Sec. 2.1)."""

    HEXAHEDRON = 0
    CYLINDER = 1
    SPHERE = 2

    @property
    def label(self) -> str:
        """Human-readable name, e.g. ``"hexahedron"``."""
        return self.name.lower()


OBJECT_OF_SURFACE: dict[SurfacePrimitive, ObjectPrimitive] = {
    SurfacePrimitive.RECTANGLE: ObjectPrimitive.HEXAHEDRON,
    SurfacePrimitive.DISK: ObjectPrimitive.CYLINDER,
    SurfacePrimitive.CYLINDRICAL_SURFACE: ObjectPrimitive.CYLINDER,
    SurfacePrimitive.SPHERICAL_CAP: ObjectPrimitive.SPHERE,
}
"""Figure 1 of the paper: the object primitive each surface primitive belongs to."""


def surfaces_of(obj: ObjectPrimitive) -> tuple[SurfacePrimitive, ...]:
    """Surface primitives an object primitive is made of (Figure 1, read forwards).

    Examples
    --------
    >>> [s.label for s in surfaces_of(ObjectPrimitive.CYLINDER)]
    ['disk', 'cylindrical surface']
    """
    return tuple(s for s, o in OBJECT_OF_SURFACE.items() if o == ObjectPrimitive(obj))
