"""The 2-D signed distance field of the kitchen's footprints (hrc_envs.scene.sdf)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch

from hrc_envs.errors import InvalidInputError, UnknownNameError
from hrc_envs.scene import (
    KITCHEN,
    LAYOUTS,
    Footprint,
    FurnitureSDF,
    SceneSDF,
    footprints,
    kitchen_mjcf,
)

PROBE_RADIUS = 1e-3
BOX = Footprint("box", (1.0, 2.0), (0.5, 0.25), 0.3)


def rotate(v: tuple[float, float], yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def on_box(local: tuple[float, float]) -> list[float]:
    return (np.array(BOX.centre_xy) + rotate(local, BOX.yaw)).tolist()


def random_points(n: int, seed: int) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-2.0, -2.5]), np.array([2.0, 2.5])  # capture area and a margin
    return torch.from_numpy(rng.uniform(lo, hi, size=(n, 2)))


def test_distance_along_a_face_at_a_corner_and_inside_a_rotated_box():
    sdf = SceneSDF(footprints=[BOX])
    points = torch.tensor(
        [
            on_box((0.5 + 0.2, 0.0)),  # 0.2 m out of the +x face
            on_box((0.1, -0.25 - 0.3)),  # 0.3 m out of the -y face
            on_box((0.5 + 0.3, 0.25 + 0.4)),  # diagonal off the (+x, +y) corner
            on_box((0.1, 0.0)),  # inside, nearest face is +-y at 0.25 m
            on_box((0.4, 0.0)),  # inside, nearest face is +x at 0.1 m
            on_box((0.5, 0.25)),  # on the corner
        ],
        dtype=torch.float64,
    )
    expected = torch.tensor([0.2, 0.3, 0.5, -0.25, -0.1, 0.0], dtype=torch.float64)
    torch.testing.assert_close(sdf(points), expected, atol=1e-12, rtol=0)


def test_kitchen_distances_for_hand_picked_points():
    apart, together = SceneSDF("apart"), SceneSDF("together")
    points = torch.tensor([[0.0, 1.2], [0.0, 0.3], [0.0, -0.8], [1.0, -1.5]], dtype=torch.float64)
    # north of the table; table centre; between the chairs; in front of shelf_laiva
    torch.testing.assert_close(
        apart(points), torch.tensor([0.5, -0.4, 0.375, 0.18], dtype=torch.float64)
    )
    torch.testing.assert_close(
        together(points), torch.tensor([0.5, -0.4, 0.01, 0.18], dtype=torch.float64)
    )


@pytest.mark.parametrize("layout", LAYOUTS)
def test_sign_agrees_with_point_in_footprint(layout):
    sdf = SceneSDF(layout)
    points = random_points(4000, seed=1)
    values = sdf(points)
    obstacles = footprints(layout)
    inside = torch.tensor(
        [any(f.contains(float(x), float(y)) for f in obstacles) for x, y in points.tolist()]
    )
    assert inside.any() and (~inside).any()
    assert ((values <= 0) == inside).all()


def probe_scene(
    layout: str, shape: str = "capsule"
) -> tuple[mujoco.MjModel, mujoco.MjData, int, list[int]]:
    """The kitchen with a probe on a mocap body: a thin vertical capsule (z 0.01 .. 2.0 m, for
    floor points) or a small sphere (for points in space)."""
    spec = mujoco.MjSpec.from_string(kitchen_mjcf(layout))
    probe = spec.worldbody.add_body(name="probe", mocap=True)
    if shape == "capsule":
        z0, z1 = 0.01, 2.0
        size, pos = [PROBE_RADIUS, (z1 - z0) / 2, 0.0], [0.0, 0.0, (z0 + z1) / 2]
        kind = mujoco.mjtGeom.mjGEOM_CAPSULE
    else:
        size, pos, kind = [PROBE_RADIUS, 0.0, 0.0], [0.0, 0.0, 0.0], mujoco.mjtGeom.mjGEOM_SPHERE
    probe.add_geom(name="probe", type=kind, size=size, pos=pos, contype=0, conaffinity=0)
    model = spec.compile()
    data = mujoco.MjData(model)
    static = [g for g in range(model.ngeom) if model.geom_contype[g] == 1]
    return model, data, model.geom("probe").id, static


@pytest.mark.parametrize("layout", LAYOUTS)
def test_outside_distance_equals_mujoco_distance_to_the_3d_furniture(layout):
    model, data, probe, static = probe_scene(layout)
    sdf = SceneSDF(layout)
    points = random_points(300, seed=2)
    values = sdf(points)
    keep = values > 1e-2
    assert keep.sum() > 200
    for (x, y), value in zip(points[keep].tolist(), values[keep].tolist(), strict=True):
        data.mocap_pos[0] = (x, y, 0.0)
        mujoco.mj_kinematics(model, data)
        nearest = min(mujoco.mj_geomDistance(model, data, probe, g, 10.0, None) for g in static)
        assert nearest + PROBE_RADIUS == pytest.approx(value, abs=1e-3), (layout, x, y)


def test_gradient_has_unit_norm_outside_and_inside_and_matches_finite_differences():
    sdf = SceneSDF("apart")
    points = random_points(500, seed=3)
    distances = sdf.distances(points)
    two_smallest = distances.topk(2, dim=-1, largest=False).values
    # stay away from the non-smooth sets: boundaries, medial axes, ties between footprints
    smooth = (two_smallest[:, 1] - two_smallest[:, 0] > 1e-3) & (two_smallest[:, 0].abs() > 1e-3)
    points = points[smooth]
    inside_local = []
    for p in points:
        f = sdf.footprints[int(sdf.nearest(p))]
        d = rotate((float(p[0]) - f.centre_xy[0], float(p[1]) - f.centre_xy[1]), -f.yaw)
        inside_local.append(
            abs(abs(d[0]) - f.half_extents_xy[0]) - abs(abs(d[1]) - f.half_extents_xy[1])
        )
    points = points[torch.tensor(np.abs(inside_local) > 1e-3)]
    grad = sdf.gradient(points)
    torch.testing.assert_close(grad.norm(dim=-1), torch.ones(len(points), dtype=torch.float64))
    eps = 1e-6
    for axis in range(2):
        step = torch.zeros(2, dtype=torch.float64)
        step[axis] = eps
        fd = (sdf(points + step) - sdf(points - step)) / (2 * eps)
        torch.testing.assert_close(grad[:, axis], fd, atol=1e-6, rtol=0)


def test_gradcheck_in_float64():
    sdf = SceneSDF("together")
    points = random_points(64, seed=4)
    values = sdf.distances(points)
    two_smallest = values.topk(2, dim=-1, largest=False).values
    points = points[
        (two_smallest[:, 1] - two_smallest[:, 0] > 1e-3) & (values.amin(-1).abs() > 1e-3)
    ]
    points.requires_grad_(True)
    assert torch.autograd.gradcheck(sdf, (points,), eps=1e-7, atol=1e-5)


def test_gradient_is_finite_on_edges_corners_centres_and_ties():
    sdf = SceneSDF(footprints=[BOX, Footprint("twin", (3.0, 2.0), (0.5, 0.25), 0.3)])
    points = torch.tensor(
        [
            on_box((0.5, 0.25)),  # corner
            on_box((0.5, 0.0)),  # edge
            on_box((0.0, 0.0)),  # centre
            on_box((0.25, 0.0)),  # inside, on the medial axis
            [2.0, 2.0],  # equidistant from both boxes
            on_box((0.5, 0.25)),
        ],
        dtype=torch.float64,
        requires_grad=True,
    )
    sdf(points).sum().backward()
    assert torch.isfinite(points.grad).all()
    assert torch.isfinite(sdf.gradient(points)).all()


def test_batches_keep_their_shape_and_dtype():
    sdf = SceneSDF()
    assert sdf(torch.zeros(3, 4, 2)).shape == (3, 4)
    assert sdf(torch.zeros(2)).shape == ()
    assert sdf(torch.zeros(5, 2, dtype=torch.float32)).dtype == torch.float32
    assert sdf(torch.zeros(5, 2, dtype=torch.float64)).dtype == torch.float64
    assert sdf.distances(torch.zeros(7, 2)).shape == (7, len(sdf.footprints))
    assert sdf.gradient(torch.zeros(3, 4, 2)).shape == (3, 4, 2)
    assert float(sdf(np.array([0.0, 1.2]))) == pytest.approx(0.5)


def test_default_footprints_are_the_kitchens():
    for layout in LAYOUTS:
        assert SceneSDF(layout).footprints == footprints(layout)
    assert SceneSDF("apart").names == (
        "table",
        "shelf_laiva",
        "shelf_vesken",
        "red_chair",
        "blue_chair",
    )


def test_gradient_keeps_no_graph_and_leaves_the_input_untouched():
    sdf = SceneSDF()
    points = torch.tensor([[0.0, 1.2]], requires_grad=True)
    grad = sdf.gradient(points)
    assert not grad.requires_grad and points.grad is None
    torch.testing.assert_close(grad, torch.tensor([[0.0, 1.0]]))


def test_unknown_layout_lists_the_valid_ones():
    with pytest.raises(UnknownNameError) as error:
        SceneSDF("kitchen_party")
    assert all(repr(name) in str(error.value) for name in LAYOUTS)


@pytest.mark.parametrize(
    "footprints_",
    [
        [],
        [Footprint("flat", (0.0, 0.0), (0.5, 0.0), 0.0)],
        [Footprint("nan", (math.nan, 0.0), (1, 1), 0)],
    ],
)
def test_bad_footprints_are_rejected(footprints_):
    with pytest.raises(InvalidInputError):
        SceneSDF(footprints=footprints_)


def test_points_must_have_two_coordinates():
    sdf = SceneSDF()
    with pytest.raises(InvalidInputError, match=r"\[\.\.\., 2\]"):
        sdf(torch.zeros(4, 3))
    with pytest.raises(InvalidInputError):
        sdf(torch.tensor(1.0))


# ---------------------------------------------------------------------- FurnitureSDF (3-D)


def random_points_3d(n: int, seed: int) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-2.0, -2.5, 0.02]), np.array([2.0, 2.5, 1.9])
    return torch.from_numpy(rng.uniform(lo, hi, size=(n, 3)))


@pytest.mark.parametrize("layout", LAYOUTS)
def test_furniture_distance_equals_mujoco_distance_to_the_furniture_geoms(layout):
    model, data, probe, static = probe_scene(layout, "sphere")
    sdf = FurnitureSDF(layout)
    assert set(sdf.names) == {model.geom(g).name for g in static}
    # points near the furniture: around the table and in front of the shelves and chairs
    rng = np.random.default_rng(5)
    near = [f.footprint() for f in KITCHEN.furniture(layout)]
    points = []
    for fp in near:
        for _ in range(40):
            local = rng.uniform(-1, 1, 2) * (np.array(fp.half_extents_xy) + 0.3)
            xy = np.array(fp.centre_xy) + rotate(tuple(local), fp.yaw)
            points.append([*xy, rng.uniform(0.02, 1.9)])
    points = torch.tensor(points, dtype=torch.float64)
    values = sdf(points)
    keep = values > 1e-2
    assert keep.sum() > 100 and (values < 0.1).sum() > 20
    for point, value in zip(points[keep].tolist(), values[keep].tolist(), strict=True):
        data.mocap_pos[0] = point
        mujoco.mj_kinematics(model, data)
        nearest = min(mujoco.mj_geomDistance(model, data, probe, g, 10.0, None) for g in static)
        assert nearest + PROBE_RADIUS == pytest.approx(value, abs=1e-3), (layout, point)


def test_furniture_sign_inside_boxes_and_under_the_table():
    sdf = FurnitureSDF("apart")
    table = next(f for f in KITCHEN.furniture("apart") if f.name == "table")
    top = next(b for b in table.boxes if b.name == "table_top")
    cx, cy = table.to_world(top.centre[:2])
    points = torch.tensor(
        [
            [cx, cy, top.centre[2]],  # in the middle of the table top
            [cx, cy, top.centre[2] - top.half_size[2] - 0.2],  # 0.2 m under it, between the legs
            [cx, cy, top.top + 0.3],  # 0.3 m above it
        ],
        dtype=torch.float64,
    )
    values = sdf(points)
    assert values[0] == pytest.approx(-top.half_size[2])
    assert values[1] > 0.15  # under the top, clear of the legs
    assert values[2] == pytest.approx(0.3)
    # the same points seen by the floor SDF are all inside the table's footprint
    assert (SceneSDF("apart")(points[:, :2]) < 0).all()


def test_furniture_gradcheck_and_shapes():
    sdf = FurnitureSDF("together")
    points = random_points_3d(64, seed=6)
    values = sdf.distances(points)
    two_smallest = values.topk(2, dim=-1, largest=False).values
    points = (
        points[(two_smallest[:, 1] - two_smallest[:, 0] > 1e-3) & (values.amin(-1).abs() > 1e-3)]
        .clone()
        .requires_grad_(True)
    )
    assert len(points) > 30
    assert torch.autograd.gradcheck(sdf, (points,), eps=1e-7, atol=1e-5)
    assert sdf(torch.zeros(3, 4, 3)).shape == (3, 4)
    assert sdf(torch.zeros(5, 3, dtype=torch.float32)).dtype == torch.float32
    assert sdf.distances(np.zeros((2, 3))).shape == (2, len(sdf.names))


def test_furniture_sdf_rejects_bad_points_and_layouts():
    sdf = FurnitureSDF()
    with pytest.raises(InvalidInputError, match=r"\[\.\.\., 3\]"):
        sdf(torch.zeros(4, 2))
    with pytest.raises(UnknownNameError) as error:
        FurnitureSDF("kitchen_party")
    assert all(repr(name) in str(error.value) for name in LAYOUTS)
