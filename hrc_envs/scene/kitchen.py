"""The MoGaze kitchen as data: the one description that builds the MJCF, the 2-D SDF and the plots.

Everything here is this project's approximation of the MoGaze capture room (see
``shared/specs/kitchen.md``); the numbers are choices, not measurements. :mod:`hrc_envs.scene.mjcf`
turns this description into MJCF, :mod:`hrc_envs.scene.sdf` into a signed distance field, and the
plots draw the same :class:`Footprint` rectangles, so the views cannot drift apart.

Conventions
-----------
- World frame z up, floor at z = 0, metres and radians.
- Every piece of furniture has a local frame whose origin is the centre of its footprint on the
  floor. Its ``yaw`` is the heading of the object's *front*, which is the local +x axis: a chair's
  seat front, a shelf's opening. Yaw 0 faces +x, ``pi / 2`` faces +y.
- A shelf board "at" height ``h`` occupies ``h .. h + board thickness``; things stand on its top
  surface. The top board of each shelf is therefore flush with the top of its side panels.
- Items are upright cylinders; an item's start position is the centre of its cylinder, resting on a
  named support :class:`Surface`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import NamedTuple

from hrc_envs.errors import UnknownNameError

__all__ = [
    "CAPTURE_AREA",
    "CAPTURE_X",
    "CAPTURE_Y",
    "KITCHEN",
    "LAYOUTS",
    "Box",
    "Footprint",
    "Furniture",
    "Item",
    "Kitchen",
    "LocalSurface",
    "Pose2D",
    "Surface",
    "chair_poses",
    "check_layout",
    "footprints",
    "surfaces",
]

CAPTURE_X: tuple[float, float] = (-1.5, 1.5)
"""x range of the MoGaze capture area, m."""
CAPTURE_Y: tuple[float, float] = (-2.0, 2.0)
"""y range of the MoGaze capture area, m."""
CAPTURE_AREA: tuple[tuple[float, float], tuple[float, float]] = (CAPTURE_X, CAPTURE_Y)
"""``((x_min, x_max), (y_min, y_max))`` of the capture area, m."""


def _tidy(*values: float) -> tuple[float, ...]:
    """Round away float noise (1e-12 m) so that derived numbers read as designed (0.225, not
    0.22500000000000003); also turns -0.0 into 0.0."""
    return tuple(round(float(v), 12) + 0.0 for v in values)


FACING_PLUS_X = 0.0
"""Yaw of an object whose front faces +x, rad."""
FACING_PLUS_Y = math.pi / 2
"""Yaw of an object whose front faces +y, rad."""


class Pose2D(NamedTuple):
    """A planar pose: position ``x``, ``y`` (m) and heading ``yaw`` (rad, about +z)."""

    x: float
    y: float
    yaw: float


class Footprint(NamedTuple):
    """A rotated rectangle on the floor (an obstacle's projection, or a support surface's extent).

    ``centre_xy`` is the rectangle's centre in the world (m), ``half_extents_xy`` its half sizes
    along its own x and y axes (m), and ``yaw`` the angle of its x axis from the world's +x (rad).
    """

    name: str
    centre_xy: tuple[float, float]
    half_extents_xy: tuple[float, float]
    yaw: float

    def corners(self) -> tuple[tuple[float, float], ...]:
        """The four corners in the world, m, counter-clockwise from the local (+x, +y) one."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.half_extents_xy
        out = []
        for lx, ly in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)):
            out.append((self.centre_xy[0] + c * lx - s * ly, self.centre_xy[1] + s * lx + c * ly))
        return tuple(out)

    def contains(self, x: float, y: float) -> bool:
        """Whether the world point ``(x, y)`` (m) lies inside or on the rectangle."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.centre_xy[0], y - self.centre_xy[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return abs(lx) <= self.half_extents_xy[0] and abs(ly) <= self.half_extents_xy[1]


@dataclass(frozen=True)
class Box:
    """One box of a piece of furniture, in the furniture's local frame.

    Attributes:
        name: MJCF geom name (unique in the kitchen), e.g. ``"table_leg_0"``.
        centre: centre of the box in the owner's local frame, m.
        half_size: half extents along the box's own axes, m.
        yaw: rotation of the box about the owner's z axis, rad.
    """

    name: str
    centre: tuple[float, float, float]
    half_size: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _tidy(*self.centre))
        object.__setattr__(self, "half_size", _tidy(*self.half_size))

    def corners_xy(self) -> tuple[tuple[float, float], ...]:
        """The box's four footprint corners in the owner's frame, m."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.half_size[0], self.half_size[1]
        return tuple(
            (self.centre[0] + c * lx - s * ly, self.centre[1] + s * lx + c * ly)
            for lx, ly in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))
        )

    @property
    def top(self) -> float:
        """Height of the box's top face in the owner's frame, m."""
        return self.centre[2] + self.half_size[2]


@dataclass(frozen=True)
class LocalSurface:
    """A horizontal support surface in its owner's local frame (see :class:`Surface`)."""

    name: str
    centre_xy: tuple[float, float]
    half_extents_xy: tuple[float, float]
    height: float
    clearance: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre_xy", _tidy(*self.centre_xy))
        object.__setattr__(self, "half_extents_xy", _tidy(*self.half_extents_xy))
        object.__setattr__(self, "height", _tidy(self.height)[0])
        object.__setattr__(self, "clearance", _tidy(self.clearance)[0])


@dataclass(frozen=True)
class Surface:
    """A horizontal support surface in the world: where things can be put down.

    Attributes:
        name: the surface's name, the name of the geom whose top it is (``"table_top"``,
            ``"shelf_laiva_board_1"``, ``"red_chair_seat"``); the MJCF has a site ``<name>_surface``
            at its centre.
        height: height of the surface above the floor, m.
        footprint: the usable rectangle in world xy (a :class:`Footprint` with the surface's name).
        clearance: free height above the surface up to the next board, m (``math.inf`` if open).
        owner: name of the furniture the surface belongs to.
    """

    name: str
    height: float
    footprint: Footprint
    clearance: float
    owner: str

    def contains(self, x: float, y: float, radius: float = 0.0) -> bool:
        """Whether a disc of ``radius`` (m) centred at world ``(x, y)`` (m) lies on the surface."""
        fp = self.footprint
        shrunk = fp._replace(
            half_extents_xy=(fp.half_extents_xy[0] - radius, fp.half_extents_xy[1] - radius)
        )
        return min(shrunk.half_extents_xy) >= 0.0 and shrunk.contains(x, y)

    def to_world(self, offset_xy: tuple[float, float]) -> tuple[float, float]:
        """World xy (m) of a point given in the surface's frame (origin at its centre), m."""
        fp = self.footprint
        c, s = math.cos(fp.yaw), math.sin(fp.yaw)
        return _tidy(  # type: ignore[return-value]
            fp.centre_xy[0] + c * offset_xy[0] - s * offset_xy[1],
            fp.centre_xy[1] + s * offset_xy[0] + c * offset_xy[1],
        )


@dataclass(frozen=True)
class Furniture:
    """A static piece of furniture made of boxes.

    Attributes:
        name: MJCF body name (``"table"``, ``"shelf_laiva"``, ``"red_chair"``, ...).
        pose: world pose of the local frame (origin at the footprint centre on the floor).
        boxes: the boxes that make it, in the local frame.
        surfaces: its support surfaces, in the local frame.
        material: name of the MJCF material of its geoms.
        rgba: colour of that material (red, green, blue, alpha in 0..1).
    """

    name: str
    pose: Pose2D
    boxes: tuple[Box, ...]
    surfaces: tuple[LocalSurface, ...]
    material: str
    rgba: tuple[float, float, float, float]

    def placed(self, pose: Pose2D) -> Furniture:
        """The same furniture at another world pose."""
        return replace(self, pose=Pose2D(*pose))

    def local_bounds_xy(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of all boxes' footprints in the local frame, m."""
        xs = [x for b in self.boxes for x, _ in b.corners_xy()]
        ys = [y for b in self.boxes for _, y in b.corners_xy()]
        return min(xs), max(xs), min(ys), max(ys)

    def to_world(self, local_xy: tuple[float, float]) -> tuple[float, float]:
        """World xy (m) of a point in the local frame (m)."""
        c, s = math.cos(self.pose.yaw), math.sin(self.pose.yaw)
        return _tidy(  # type: ignore[return-value]
            self.pose.x + c * local_xy[0] - s * local_xy[1],
            self.pose.y + s * local_xy[0] + c * local_xy[1],
        )

    def footprint(self) -> Footprint:
        """The furniture projected on the floor: the local bounding rectangle of all its boxes."""
        x0, x1, y0, y1 = self.local_bounds_xy()
        centre = self.to_world(((x0 + x1) / 2, (y0 + y1) / 2))
        half = _tidy((x1 - x0) / 2, (y1 - y0) / 2)
        return Footprint(self.name, centre, half, self.pose.yaw)  # type: ignore[arg-type]

    def world_surfaces(self) -> tuple[Surface, ...]:
        """Its support surfaces in the world frame."""
        return tuple(
            Surface(
                name=s.name,
                height=s.height,
                footprint=Footprint(
                    s.name, self.to_world(s.centre_xy), s.half_extents_xy, self.pose.yaw
                ),
                clearance=s.clearance,
                owner=self.name,
            )
            for s in self.surfaces
        )

    @property
    def height(self) -> float:
        """Height of its highest point above the floor, m."""
        return max(b.top for b in self.boxes)


@dataclass(frozen=True)
class Item:
    """A movable item: an upright solid cylinder with a free joint.

    Attributes:
        name: MJCF body, geom and free-joint name (``"plate_red"``, ``"jug"``, ...).
        radius: cylinder radius, m.
        height: cylinder height, m.
        mass: kg.
        rgba: colour (0..1).
        surface: name of the support surface it starts on.
        start: start position of the cylinder's centre in the world, m (upright, no rotation).
    """

    name: str
    radius: float
    height: float
    mass: float
    rgba: tuple[float, float, float, float]
    surface: str
    start: tuple[float, float, float]


# --------------------------------------------------------------------------------------------------
# The numbers (this project's choices; see shared/specs/kitchen.md).

TABLE_POSE = Pose2D(0.00, 0.30, 0.0)
TABLE_TOP_SIZE = (1.60, 0.80, 0.03)  # w x d x thickness, m
TABLE_HEIGHT = 0.75  # top surface, m
TABLE_LEG = 0.05  # square leg side, m
TABLE_LEG_INSET = 0.025  # from the top's edge to the leg's outer face, m

SHELF_BOARD_THICKNESS = 0.02  # m
SHELF_PANEL_THICKNESS = 0.02  # side panels, m
SHELF_BACK_THICKNESS = 0.01  # back panel, m

CHAIR_SEAT = (0.45, 0.45)  # w x d, m
CHAIR_SEAT_HEIGHT = 0.46  # top surface of the seat, m
CHAIR_SEAT_THICKNESS = 0.03  # m
CHAIR_BACK_HEIGHT = 0.90  # top of the backrest, m
CHAIR_BACK_THICKNESS = 0.03  # m, standing on the back edge of the seat
CHAIR_LEG = 0.03  # square leg side, m

RED = (0.80, 0.15, 0.15, 1.0)
GREEN = (0.20, 0.65, 0.25, 1.0)
BLUE = (0.15, 0.30, 0.80, 1.0)
PINK = (0.95, 0.50, 0.70, 1.0)
WOOD = (0.62, 0.45, 0.28, 1.0)
SHELF_WHITE = (0.92, 0.92, 0.90, 1.0)
CHAIR_RED = (0.70, 0.12, 0.10, 1.0)
CHAIR_BLUE = (0.12, 0.22, 0.65, 1.0)
JUG_GREY = (0.70, 0.78, 0.82, 1.0)
BOWL_CREAM = (0.93, 0.88, 0.74, 1.0)

_LAYOUT_TABLE: dict[str, dict[str, Pose2D]] = {
    "apart": {
        "red_chair": Pose2D(-0.60, -0.80, FACING_PLUS_Y),
        "blue_chair": Pose2D(0.60, -0.80, FACING_PLUS_Y),
    },
    "together": {
        "red_chair": Pose2D(-0.235, -0.80, FACING_PLUS_Y),
        "blue_chair": Pose2D(0.235, -0.80, FACING_PLUS_Y),
    },
    "side": {
        "red_chair": Pose2D(-1.05, 0.30, FACING_PLUS_X),
        "blue_chair": Pose2D(0.60, -0.80, FACING_PLUS_Y),
    },
}

LAYOUTS: tuple[str, ...] = tuple(_LAYOUT_TABLE)
"""The chair layouts, in recording order: ``("apart", "together", "side")``."""

# Items: (name, diameter, height, mass, colour, start surface, offset in the surface frame).
# The surface frame of a shelf board has +x towards the opening and +y along the board. Plates are
# 0.26 m across and the shelves only 0.23 m deep inside, so a plate stands 5 mm clear of the back
# panel and overhangs the board's front edge by 3.5 cm; its centre is well over the board.
_RGBA = tuple[float, float, float, float]
_ITEMS: tuple[tuple[str, float, float, float, _RGBA, str, tuple[float, float]], ...] = (
    ("plate_red", 0.26, 0.02, 0.45, RED, "shelf_laiva_board_1", (0.02, 0.145)),
    ("plate_green", 0.26, 0.02, 0.45, GREEN, "shelf_laiva_board_1", (0.02, -0.145)),
    ("plate_blue", 0.26, 0.02, 0.45, BLUE, "shelf_laiva_board_2", (0.02, 0.145)),
    ("plate_pink", 0.26, 0.02, 0.45, PINK, "shelf_laiva_board_2", (0.02, -0.145)),
    ("cup_red", 0.08, 0.10, 0.20, RED, "shelf_vesken_board_1", (0.0, 0.225)),
    ("cup_green", 0.08, 0.10, 0.20, GREEN, "shelf_vesken_board_1", (0.0, 0.075)),
    ("cup_blue", 0.08, 0.10, 0.20, BLUE, "shelf_vesken_board_1", (0.0, -0.075)),
    ("cup_pink", 0.08, 0.10, 0.20, PINK, "shelf_vesken_board_1", (0.0, -0.225)),
    ("jug", 0.13, 0.22, 0.60, JUG_GREY, "table_top", (0.40, 0.0)),
    ("bowl", 0.18, 0.08, 0.30, BOWL_CREAM, "table_top", (-0.40, 0.0)),
)


def _table() -> Furniture:
    w, d, t = TABLE_TOP_SIZE
    top = Box("table_top", (0.0, 0.0, TABLE_HEIGHT - t / 2), (w / 2, d / 2, t / 2))
    leg_h = TABLE_HEIGHT - t
    lx = w / 2 - TABLE_LEG_INSET - TABLE_LEG / 2
    ly = d / 2 - TABLE_LEG_INSET - TABLE_LEG / 2
    legs = tuple(
        Box(
            f"table_leg_{i}",
            (sx * lx, sy * ly, leg_h / 2),
            (TABLE_LEG / 2, TABLE_LEG / 2, leg_h / 2),
        )
        for i, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)))
    )
    surface = LocalSurface("table_top", (0.0, 0.0), (w / 2, d / 2), TABLE_HEIGHT)
    return Furniture("table", TABLE_POSE, (top, *legs), (surface,), "wood", WOOD)


def _shelf(
    name: str, pose: Pose2D, width: float, depth: float, height: float, boards: tuple[float, ...]
) -> Furniture:
    """A bookcase opening towards local +x: side panels, a back panel and boards (lower faces)."""
    p, b, t = SHELF_PANEL_THICKNESS, SHELF_BACK_THICKNESS, SHELF_BOARD_THICKNESS
    inner_half_w = width / 2 - p
    panels = (
        Box(f"{name}_side_0", (0.0, width / 2 - p / 2, height / 2), (depth / 2, p / 2, height / 2)),
        Box(
            f"{name}_side_1", (0.0, -width / 2 + p / 2, height / 2), (depth / 2, p / 2, height / 2)
        ),
        Box(
            f"{name}_back", (-depth / 2 + b / 2, 0.0, height / 2), (b / 2, inner_half_w, height / 2)
        ),
    )
    board_x = b / 2  # boards span from the back panel to the front edge
    board_half = ((depth - b) / 2, inner_half_w, t / 2)
    board_boxes = tuple(
        Box(f"{name}_board_{k}", (board_x, 0.0, h + t / 2), board_half)
        for k, h in enumerate(boards)
    )
    surfaces = tuple(
        LocalSurface(
            f"{name}_board_{k}",
            (board_x, 0.0),
            board_half[:2],
            h + t,
            (boards[k + 1] - (h + t)) if k + 1 < len(boards) else math.inf,
        )
        for k, h in enumerate(boards)
    )
    return Furniture(name, pose, panels + board_boxes, surfaces, "shelf_white", SHELF_WHITE)


def _chair(name: str, material: str, rgba: tuple[float, float, float, float]) -> Furniture:
    """A chair facing local +x, origin under the seat centre; pose set by the layout."""
    w, d = CHAIR_SEAT
    st, bt = CHAIR_SEAT_THICKNESS, CHAIR_BACK_THICKNESS
    seat = Box(f"{name}_seat", (0.0, 0.0, CHAIR_SEAT_HEIGHT - st / 2), (d / 2, w / 2, st / 2))
    back_h = CHAIR_BACK_HEIGHT - CHAIR_SEAT_HEIGHT
    back = Box(
        f"{name}_back",
        (-d / 2 + bt / 2, 0.0, CHAIR_SEAT_HEIGHT + back_h / 2),
        (bt / 2, w / 2, back_h / 2),
    )
    leg_h = CHAIR_SEAT_HEIGHT - st
    lx, ly = d / 2 - CHAIR_LEG / 2, w / 2 - CHAIR_LEG / 2
    legs = tuple(
        Box(
            f"{name}_leg_{i}",
            (sx * lx, sy * ly, leg_h / 2),
            (CHAIR_LEG / 2, CHAIR_LEG / 2, leg_h / 2),
        )
        for i, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)))
    )
    seat_surface = LocalSurface(
        f"{name}_seat", (bt / 2, 0.0), ((d - bt) / 2, w / 2), CHAIR_SEAT_HEIGHT
    )
    pose = _LAYOUT_TABLE[LAYOUTS[0]][name]
    return Furniture(name, pose, (seat, back, *legs), (seat_surface,), material, rgba)


def check_layout(layout: str) -> str:
    """Return ``layout`` if it is a known chair layout, else raise :class:`UnknownNameError`."""
    if isinstance(layout, str) and layout in _LAYOUT_TABLE:
        return layout
    raise UnknownNameError("chair layout", layout, LAYOUTS)


@dataclass(frozen=True)
class Kitchen:
    """The whole kitchen: fixed furniture, the two chairs with their layouts, and the items.

    Attributes:
        table: the table.
        shelves: ``shelf_laiva`` (big) and ``shelf_vesken`` (small).
        chairs: ``red_chair`` and ``blue_chair``, posed as in the first layout.
        layouts: chair poses per layout name (read-only mapping ``{layout: {chair: Pose2D}}``).
        items: the ten movable items at their start poses.
        capture_area: ``((x_min, x_max), (y_min, y_max))`` of the capture area, m.
    """

    table: Furniture
    shelves: tuple[Furniture, ...]
    chairs: tuple[Furniture, ...]
    layouts: Mapping[str, Mapping[str, Pose2D]]
    items: tuple[Item, ...]
    capture_area: tuple[tuple[float, float], tuple[float, float]] = field(default=CAPTURE_AREA)

    @property
    def fixed(self) -> tuple[Furniture, ...]:
        """Furniture that never moves: the table and the shelves."""
        return (self.table, *self.shelves)

    def check_layout(self, layout: str) -> str:
        """Return ``layout`` if known, else raise :class:`UnknownNameError` listing valid ones."""
        if isinstance(layout, str) and layout in self.layouts:
            return layout
        raise UnknownNameError("chair layout", layout, tuple(self.layouts))

    def chair_poses(self, layout: str = "apart") -> dict[str, Pose2D]:
        """``{chair name: Pose2D(x, y, yaw)}`` of the chairs' seat centres in ``layout``."""
        return dict(self.layouts[self.check_layout(layout)])

    def furniture(self, layout: str = "apart") -> tuple[Furniture, ...]:
        """Table, shelves and chairs, the chairs placed as in ``layout``."""
        poses = self.chair_poses(layout)
        return (*self.fixed, *(c.placed(poses[c.name]) for c in self.chairs))

    def footprints(self, layout: str = "apart") -> tuple[Footprint, ...]:
        """The obstacles projected on the floor: table, two shelves, two chairs (in ``layout``)."""
        return tuple(f.footprint() for f in self.furniture(layout))

    def surfaces(self, layout: str = "apart") -> tuple[Surface, ...]:
        """All support surfaces: table top, each shelf board's top, chair seats (in ``layout``)."""
        return tuple(s for f in self.furniture(layout) for s in f.world_surfaces())

    def surface(self, name: str, layout: str = "apart") -> Surface:
        """The support surface called ``name``."""
        found = {s.name: s for s in self.surfaces(layout)}
        if name not in found:
            raise UnknownNameError("surface", name, tuple(found))
        return found[name]

    def item(self, name: str) -> Item:
        """The item called ``name``."""
        for it in self.items:
            if it.name == name:
                return it
        raise UnknownNameError("item", name, tuple(i.name for i in self.items))


def _build() -> Kitchen:
    table = _table()
    shelves = (
        _shelf(
            "shelf_laiva",
            Pose2D(1.00, -1.80, FACING_PLUS_Y),
            0.62,
            0.24,
            1.65,
            (0.05, 0.43, 0.81, 1.19, 1.63),
        ),
        _shelf(
            "shelf_vesken",
            Pose2D(-1.00, -1.80, FACING_PLUS_Y),
            0.71,
            0.23,
            1.00,
            (0.05, 0.50, 0.98),
        ),
    )
    chairs = (
        _chair("red_chair", "chair_red", CHAIR_RED),
        _chair("blue_chair", "chair_blue", CHAIR_BLUE),
    )
    by_name = {s.name: s for f in (table, *shelves) for s in f.world_surfaces()}
    items = []
    for name, diameter, height, mass, rgba, surface, offset in _ITEMS:
        x, y = by_name[surface].to_world(offset)
        (z,) = _tidy(by_name[surface].height + height / 2)
        items.append(Item(name, diameter / 2, height, mass, rgba, surface, (x, y, z)))
    layouts = MappingProxyType({k: MappingProxyType(dict(v)) for k, v in _LAYOUT_TABLE.items()})
    return Kitchen(table, shelves, chairs, layouts, tuple(items))


KITCHEN: Kitchen = _build()
"""The kitchen of this project (see the module docstring for the conventions)."""


def chair_poses(layout: str = "apart") -> dict[str, Pose2D]:
    """``{chair name: Pose2D(x, y, yaw)}`` of the chairs in ``layout`` (m, rad; yaw: seat front)."""
    return KITCHEN.chair_poses(layout)


def footprints(layout: str = "apart") -> tuple[Footprint, ...]:
    """Floor footprints of ``table``, ``shelf_laiva``, ``shelf_vesken`` and the two chairs."""
    return KITCHEN.footprints(layout)


def surfaces(layout: str = "apart") -> tuple[Surface, ...]:
    """Named horizontal support surfaces (table top, shelf boards, chair seats) in ``layout``."""
    return KITCHEN.surfaces(layout)
