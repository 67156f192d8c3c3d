"""Signed distance fields of the kitchen's obstacles, in torch: on the floor and in space.

:class:`SceneSDF` (thesis Fig. 4.4) is 2-D: the floor footprints of the table, both shelves and
both chairs (:func:`hrc_envs.scene.kitchen.footprints`), rotated rectangles, for the bases of the
human and the robot. :class:`FurnitureSDF` is 3-D: the boxes the furniture is built of (the
table top and legs, the shelves' sides, back and boards, the chairs' seats, backs and legs,
exactly the geoms of the MJCF scene), for points that move in space, such as Pepper's hand. Both
give the exact Euclidean signed distance to the union: positive outside, negative inside, zero on
the boundary, in metres. They are batched (``[..., 2]`` or ``[..., 3] -> [...]``) and
differentiable; the gradient is finite everywhere (on edges, at corners, inside) and has unit norm
almost everywhere.

The planner keeps its own safety margin: ``sdf(p) >= margin``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from hrc_envs.errors import InvalidInputError
from hrc_envs.scene import kitchen as _kitchen
from hrc_envs.scene.kitchen import Footprint

__all__ = ["FurnitureSDF", "SceneSDF", "box_sdf"]


def box_sdf(
    xy: torch.Tensor,
    centre: torch.Tensor,
    half_extents: torch.Tensor,
    yaw: torch.Tensor,
) -> torch.Tensor:
    """Exact signed distance from points to rectangles (2-D) or boxes (3-D) turned about z.

    Args:
        xy: points, shape ``[..., D]`` with ``D`` 2 (floor) or 3 (space), m.
        centre: rectangle or box centres, shape ``[B, D]``, m.
        half_extents: half sizes along each one's own axes, shape ``[B, D]``, m (> 0).
        yaw: angle of each one's x axis from the world's +x (about the vertical), ``[B]``, rad.

    Returns:
        Signed distances, shape ``[..., B]``, m (negative inside).
    """
    return _box_distance(xy.unsqueeze(-2) - centre, half_extents, yaw)


def _box_distance(
    delta: torch.Tensor, half_extents: torch.Tensor, yaw: torch.Tensor
) -> torch.Tensor:
    """Signed distance for ``delta [..., D]`` (point minus box centre, world axes) to boxes of
    ``half_extents [..., D]`` turned by ``yaw [...]``, all broadcast together: ``[...]``."""
    cos, sin = torch.cos(yaw), torch.sin(yaw)
    local_x = cos * delta[..., 0] + sin * delta[..., 1]
    local_y = -sin * delta[..., 0] + cos * delta[..., 1]
    local = torch.stack((local_x, local_y, *delta[..., 2:].unbind(-1)), dim=-1)
    q = local.abs() - half_extents  # [..., D]
    outside_sq = q.clamp(min=0.0).square().sum(dim=-1)
    # sqrt has an infinite derivative at 0 (on the boundary and inside); route those points through
    # a constant so that the gradient stays finite while the value stays exact.
    positive = outside_sq > 0
    outside = torch.where(positive, torch.sqrt(torch.where(positive, outside_sq, 1.0)), 0.0)
    inside = q.amax(dim=-1).clamp(max=0.0)
    return outside + inside


class SceneSDF(torch.nn.Module):
    """Signed distance (m) from floor points to the union of the kitchen's obstacle footprints.

    Args:
        layout: chair layout whose footprints to use (ignored when ``footprints`` is given).
        footprints: explicit obstacle rectangles instead of the kitchen's.

    Example::

        sdf = SceneSDF("together")
        d = sdf(torch.tensor([[0.0, -0.8], [0.0, 1.2]]))  # tensor([0.0100, 0.5000])

    Raises:
        UnknownNameError: unknown ``layout`` (the message lists the valid ones).
        InvalidInputError: no footprints, or a footprint with a non-positive or non-finite size.
    """

    centres: torch.Tensor
    half_extents: torch.Tensor
    yaws: torch.Tensor

    def __init__(self, layout: str = "apart", footprints: Sequence[Footprint] | None = None):
        super().__init__()
        if footprints is None:
            footprints = _kitchen.footprints(_kitchen.check_layout(layout))
            self.layout: str | None = layout
        else:
            self.layout = None
        fps = tuple(Footprint(*f) for f in footprints)
        if not fps:
            raise InvalidInputError("SceneSDF needs at least one footprint; got none")
        centres = np.array([f.centre_xy for f in fps], dtype=np.float64)
        halves = np.array([f.half_extents_xy for f in fps], dtype=np.float64)
        yaws = np.array([f.yaw for f in fps], dtype=np.float64)
        if centres.shape != (len(fps), 2) or halves.shape != (len(fps), 2):
            raise InvalidInputError(
                "every footprint needs centre_xy and half_extents_xy of 2 numbers each"
            )
        bad = [
            f.name
            for f, c, h, y in zip(fps, centres, halves, yaws, strict=True)
            if not (np.isfinite(c).all() and np.isfinite(h).all() and np.isfinite(y))
            or (h <= 0).any()
        ]
        if bad:
            raise InvalidInputError(
                f"footprints {bad} have non-finite numbers or non-positive half extents; "
                "half extents must be > 0 m"
            )
        self.footprints: tuple[Footprint, ...] = fps
        self.names: tuple[str, ...] = tuple(f.name for f in fps)
        self.register_buffer("centres", torch.from_numpy(centres))
        self.register_buffer("half_extents", torch.from_numpy(halves))
        self.register_buffer("yaws", torch.from_numpy(yaws))

    def _points(self, xy: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        if not isinstance(xy, torch.Tensor):
            xy = torch.as_tensor(np.asarray(xy, dtype=np.float64), device=self.centres.device)
        if not xy.is_floating_point():
            xy = xy.to(torch.get_default_dtype())
        if xy.ndim == 0 or xy.shape[-1] != 2:
            raise InvalidInputError(
                f"SceneSDF expects points of shape [..., 2] (x, y in m); got {tuple(xy.shape)}"
            )
        return xy

    def distances(self, xy: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Signed distance to each footprint, shape ``[..., n_footprints]`` (order: ``names``), m.

        ``xy``: points, shape ``[..., 2]``, m; the result has its dtype and device.
        """
        xy = self._points(xy)
        return box_sdf(
            xy,
            self.centres.to(xy),
            self.half_extents.to(xy),
            self.yaws.to(xy),
        )

    def forward(self, xy: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Signed distance to the union of the footprints, shape ``[...]``, m.

        ``xy``: points, shape ``[..., 2]``, m (tensors keep their gradient; arrays are converted).
        """
        return self.distances(xy).amin(dim=-1)

    def nearest(self, xy: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Index (into ``names``) of the footprint with the smallest signed distance, ``[...]``."""
        return self.distances(xy).argmin(dim=-1)

    def gradient(self, xy: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Spatial gradient of :meth:`forward`, shape ``[..., 2]`` (unit norm almost everywhere).

        Computed by autograd on a detached copy of ``xy``; the result carries no graph.
        """
        points = self._points(xy).detach().clone().requires_grad_(True)
        with torch.enable_grad():
            (grad,) = torch.autograd.grad(self.forward(points).sum(), points)
        return grad

    def extra_repr(self) -> str:
        layout = f"layout={self.layout!r}, " if self.layout is not None else ""
        return f"{layout}footprints={list(self.names)}"


class FurnitureSDF(torch.nn.Module):
    """Signed distance (m) from points in space to the union of the kitchen's furniture boxes.

    The boxes are those of :meth:`hrc_envs.scene.kitchen.Kitchen.furniture` (the MJCF scene's
    static geoms): a point under the table top between its legs is outside, one inside a shelf
    board is inside.

    Args:
        layout: chair layout.

    Example::

        sdf = FurnitureSDF("apart")
        d = sdf(torch.tensor([[0.0, 0.0, 1.0]]))  # 1 m above the floor over the table: 0.25 m

    Raises:
        UnknownNameError: unknown ``layout`` (the message lists the valid ones).
    """

    centres: torch.Tensor
    half_extents: torch.Tensor
    yaws: torch.Tensor

    def __init__(self, layout: str = "apart"):
        super().__init__()
        self.layout = _kitchen.check_layout(layout)
        names, centres, halves, yaws = [], [], [], []
        for furniture in _kitchen.KITCHEN.furniture(self.layout):
            for box in furniture.boxes:
                names.append(box.name)
                centres.append((*furniture.to_world(box.centre[:2]), box.centre[2]))
                halves.append(box.half_size)
                yaws.append(furniture.pose.yaw + box.yaw)
        self.names: tuple[str, ...] = tuple(names)
        self.register_buffer("centres", torch.tensor(centres, dtype=torch.float64))
        self.register_buffer("half_extents", torch.tensor(halves, dtype=torch.float64))
        self.register_buffer("yaws", torch.tensor(yaws, dtype=torch.float64))

    def distances(self, points: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Signed distance to each box, shape ``[..., n_boxes]`` (order: ``names``), m.

        ``points``: shape ``[..., 3]`` (x, y, z in m); the result has their dtype and device.
        """
        points = self._check(points)
        return box_sdf(
            points, self.centres.to(points), self.half_extents.to(points), self.yaws.to(points)
        )

    def _check(self, points: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        if not isinstance(points, torch.Tensor):
            points = torch.as_tensor(
                np.asarray(points, dtype=np.float64), device=self.centres.device
            )
        if not points.is_floating_point():
            points = points.to(torch.get_default_dtype())
        if points.ndim == 0 or points.shape[-1] != 3:
            raise InvalidInputError(
                f"FurnitureSDF expects points of shape [..., 3] (x, y, z in m); got "
                f"{tuple(points.shape)}"
            )
        return points

    def forward(self, points: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Signed distance to the union of the boxes, shape ``[...]``, m.

        The nearest box is found without a graph and only its distance is computed again with
        one: the same value and gradient as the minimum over all boxes (whose gradient is the
        nearest box's), with a graph as many times smaller as there are boxes (31) for the planner's
        Jacobians.
        """
        points = self._check(points)
        with torch.no_grad():
            nearest = self.nearest(points)
        return _box_distance(
            points - self.centres.to(points)[nearest],
            self.half_extents.to(points)[nearest],
            self.yaws.to(points)[nearest],
        )

    def nearest(self, points: torch.Tensor | np.ndarray | Sequence[float]) -> torch.Tensor:
        """Index (into ``names``) of the box with the smallest signed distance, ``[...]``."""
        return self.distances(points).argmin(dim=-1)

    def extra_repr(self) -> str:
        return f"layout={self.layout!r}, boxes={len(self.names)}"
