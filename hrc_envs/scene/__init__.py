"""The MoGaze kitchen as data, and the views built from it: MJCF and signed distance fields.

:mod:`hrc_envs.scene.kitchen` holds the one description (dimensions, poses, chair layouts, items);
:mod:`hrc_envs.scene.mjcf` turns it into MJCF, :mod:`hrc_envs.scene.sdf` into the planner's SDF, and
:mod:`hrc_envs.scene.compose` composes kitchen, Pepper and the avatar into a task scene.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hrc_envs.scene.compose import HUMAN_PREFIX, ROBOT_PREFIX, Scene, compose_scene
from hrc_envs.scene.kitchen import (
    CAPTURE_AREA,
    CAPTURE_X,
    CAPTURE_Y,
    KITCHEN,
    LAYOUTS,
    Box,
    Footprint,
    Furniture,
    Item,
    Kitchen,
    LocalSurface,
    Pose2D,
    Surface,
    chair_poses,
    check_layout,
    footprints,
    surfaces,
)
from hrc_envs.scene.sdf import FurnitureSDF, SceneSDF, box_sdf

if TYPE_CHECKING:
    from hrc_envs.scene.mjcf import (
        TIMESTEP,
        apply_layout,
        kitchen_mjcf,
        kitchen_xml_path,
        write_kitchen_xml,
    )

# The MJCF names load on first use, so that ``python -m hrc_envs.scene.mjcf`` (which regenerates
# kitchen.xml) does not find its own module already imported by this package.
_MJCF_NAMES = ("TIMESTEP", "apply_layout", "kitchen_mjcf", "kitchen_xml_path", "write_kitchen_xml")


def __getattr__(name: str) -> Any:
    if name in _MJCF_NAMES:
        from hrc_envs.scene import mjcf

        return getattr(mjcf, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CAPTURE_AREA",
    "CAPTURE_X",
    "CAPTURE_Y",
    "HUMAN_PREFIX",
    "KITCHEN",
    "LAYOUTS",
    "ROBOT_PREFIX",
    "TIMESTEP",
    "Box",
    "Footprint",
    "Furniture",
    "FurnitureSDF",
    "Item",
    "Kitchen",
    "LocalSurface",
    "Pose2D",
    "Scene",
    "SceneSDF",
    "Surface",
    "apply_layout",
    "box_sdf",
    "chair_poses",
    "check_layout",
    "compose_scene",
    "footprints",
    "kitchen_mjcf",
    "kitchen_xml_path",
    "surfaces",
    "write_kitchen_xml",
]
