"""Arm-clearance constraints: Pepper's arms keep clear of the furniture and of the human's body.

The thesis's constraints see Pepper only as its base (a disc for the scene, a point for the base
clearance). In the env it is the arm reaching for a handover that touches: on 20 validation
handovers of the rollout MPC, 9 of the 12 failures were Pepper's wrist against the table, a chair
or the human's body (``baselines/results/rollout_val/README.md``). These constraints model both
arms as spheres on Pepper's frames (:data:`ARM_SPHERES`) and keep them

- out of the furniture's boxes (:class:`ArmSceneConstraint`, through the 3-D
  :class:`~hrc_envs.scene.FurnitureSDF`), and
- off the human's trunk, shoulders, arms and thighs (:class:`ArmHumanConstraint`, capsules between
  FK joints, :data:`BODY_CAPSULES`; the human's hands are left out: the hands meet at a handover),

each with a ``margin`` (m) on top of the radii. At every step the worst sphere (or sphere-capsule
pair) counts; the steps are aggregated as the other for-all constraints.
"""

from __future__ import annotations

import functools

import torch
from torch import Tensor

from hrc_envs.errors import InvalidInputError
from hrc_envs.kinematics.human import JOINT_NAMES
from hrc_envs.plan.aggregate import Aggregation
from hrc_envs.plan.constraints.base import StepConstraint, TimeSpec, safe_norm
from hrc_envs.plan.trajectories import Trajectories
from hrc_envs.scene import FurnitureSDF

__all__ = ["ARM_SPHERES", "BODY_CAPSULES", "ArmHumanConstraint", "ArmSceneConstraint"]

ARM_SPHERES: tuple[tuple[str, float], ...] = (
    ("RElbow", 0.045),
    ("r_wrist", 0.075),
    ("r_palm", 0.05),
    ("LElbow", 0.045),
    ("l_wrist", 0.075),
    ("l_palm", 0.05),
)
"""(Pepper frame, radius m) of the spheres that stand for the arms: per arm the elbow (its
collision sphere, 0.035 m, and the forearm's capsule, 0.038 m), the wrist (the hand's collision
capsule, radius 0.05 m, reaches 2.5 cm behind the wrist frame) and the palm (the capsule's far
end). The left arm stays at its home pose, but the base carries it."""

BODY_CAPSULES: tuple[tuple[str, str, float], ...] = (
    ("base", "pelvis", 0.09),
    ("base", "lHip", 0.08),
    ("base", "rHip", 0.08),
    ("pelvis", "torso", 0.10),
    ("torso", "neck", 0.11),
    ("torso", "linnerShoulder", 0.06),
    ("torso", "rinnerShoulder", 0.06),
    ("linnerShoulder", "lShoulder", 0.05),
    ("rinnerShoulder", "rShoulder", 0.05),
    ("lShoulder", "lElbow", 0.045),
    ("rShoulder", "rElbow", 0.045),
    ("lElbow", "lWrist", 0.038),
    ("rElbow", "rWrist", 0.038),
    ("lHip", "lKnee", 0.065),
    ("rHip", "rKnee", 0.065),
)
"""(joint, joint, radius m) of the human's capsules the arms keep clear of: the avatar's trunk and
hips, shoulders, upper arms, forearms and thighs (the radii of its collision capsules)."""


@functools.lru_cache(maxsize=1)
def _pepper_frames() -> tuple[str, ...]:
    from hrc_envs.kinematics.pepper import PepperKinematics

    return PepperKinematics().frame_names


def _check_spheres(spheres: object) -> tuple[tuple[str, float], ...]:
    frames = _pepper_frames()
    try:
        out = tuple((str(name), float(radius)) for name, radius in spheres)  # type: ignore[attr-defined]
    except (TypeError, ValueError) as error:
        raise InvalidInputError(
            f"spheres must be (Pepper frame, radius m) pairs, got {spheres!r}"
        ) from error
    if not out:
        raise InvalidInputError("spheres must name at least one (Pepper frame, radius m) pair")
    for name, radius in out:
        if name not in frames:
            raise InvalidInputError(
                f"unknown Pepper frame {name!r} in spheres; valid: {', '.join(frames)}"
            )
        if not radius >= 0:
            raise InvalidInputError(f"sphere radius of {name!r} must be >= 0 m, got {radius!r}")
    return out


def _check_margin(margin: object) -> float:
    if isinstance(margin, bool) or not isinstance(margin, int | float) or not margin >= 0:
        raise InvalidInputError(f"margin must be a distance >= 0 m, got {margin!r}")
    return float(margin)


def _sphere_centres(traj: Trajectories, spheres: tuple[tuple[str, float], ...]) -> Tensor:
    """``[..., T, S, 3]`` the spheres' centres along the robot's trajectory."""
    return torch.stack([traj.robot_frame(name) for name, _ in spheres], dim=-2)


class ArmSceneConstraint(StepConstraint):
    """``max_s (r_s + margin - sdf(c_s(t))) <= 0``: the arms' spheres stay out of the furniture.

    Args:
        sdf: the kitchen's :class:`~hrc_envs.scene.FurnitureSDF` (3-D).
        spheres: (Pepper frame, radius m) pairs, default :data:`ARM_SPHERES`.
        margin: extra clearance (m).
        time: steps checked (default all).
        aggregation: default smooth max over windows of 10 steps, temperature 0.01 m.
    """

    def __init__(
        self,
        sdf: FurnitureSDF,
        *,
        spheres: tuple[tuple[str, float], ...] = ARM_SPHERES,
        margin: float = 0.02,
        time: TimeSpec = "any",
        aggregation: Aggregation | None = None,
        name: str = "arm_scene",
    ) -> None:
        if not isinstance(sdf, FurnitureSDF):
            raise InvalidInputError(f"sdf must be a FurnitureSDF, got {type(sdf).__name__}")
        self.sdf = sdf
        self.spheres = _check_spheres(spheres)
        self.robot_frames = tuple(name for name, _ in self.spheres)
        self.margin = _check_margin(margin)
        self._setup(
            name,
            ("robot",),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def clearance(self, traj: Trajectories) -> Tensor:
        """``[..., T, S]`` signed distance (m) of each sphere's surface to the furniture."""
        radii = torch.tensor([r for _, r in self.spheres], dtype=traj.robot.dtype)
        return self.sdf(_sphere_centres(traj, self.spheres)) - radii

    def per_step(self, traj: Trajectories) -> Tensor:
        return (self.margin - self.clearance(traj)).amax(dim=-1)


def _point_segment_distance(p: Tensor, a: Tensor, b: Tensor) -> Tensor:
    """Distance (m) from points ``p [..., 3]`` to segments from ``a`` to ``b`` (``[..., 3]``),
    all broadcast together."""
    ab = b - a
    t = ((p - a) * ab).sum(-1) / ab.square().sum(-1).clamp_min(1e-12)
    closest = a + t.clamp(0.0, 1.0).unsqueeze(-1) * ab
    return safe_norm(p - closest)


class ArmHumanConstraint(StepConstraint):
    """``max_{s,c} (r_s + r_c + margin - dist(c_s(t), capsule_c(t))) <= 0``: the arms' spheres
    stay off the human's body (its hands excepted).

    Args:
        spheres: (Pepper frame, radius m) pairs, default :data:`ARM_SPHERES`.
        capsules: (human joint, human joint, radius m), default :data:`BODY_CAPSULES`.
        margin: extra clearance (m).
        time: steps checked (default all).
        aggregation: default smooth max over windows of 10 steps, temperature 0.01 m.
    """

    def __init__(
        self,
        *,
        spheres: tuple[tuple[str, float], ...] = ARM_SPHERES,
        capsules: tuple[tuple[str, str, float], ...] = BODY_CAPSULES,
        margin: float = 0.02,
        time: TimeSpec = "any",
        aggregation: Aggregation | None = None,
        name: str = "arm_human",
    ) -> None:
        self.spheres = _check_spheres(spheres)
        self.robot_frames = tuple(name for name, _ in self.spheres)
        try:
            caps = tuple((str(a), str(b), float(r)) for a, b, r in capsules)
        except (TypeError, ValueError) as error:
            raise InvalidInputError(
                f"capsules must be (human joint, human joint, radius m), got {capsules!r}"
            ) from error
        for a, b, r in caps:
            for joint in (a, b):
                if joint not in JOINT_NAMES:
                    raise InvalidInputError(
                        f"unknown human joint {joint!r} in capsules; valid: {', '.join(JOINT_NAMES)}"
                    )
            if not r >= 0:
                raise InvalidInputError(f"capsule radius {a}-{b} must be >= 0 m, got {r!r}")
        if not caps:
            raise InvalidInputError("capsules must name at least one (joint, joint, radius m)")
        self.capsules = caps
        self.margin = _check_margin(margin)
        self._ends = (
            [JOINT_NAMES.index(a) for a, _, _ in caps],
            [JOINT_NAMES.index(b) for _, b, _ in caps],
        )
        self._setup(
            name,
            ("human", "robot"),
            time,
            aggregation or Aggregation("smooth", window=10, temperature=0.01),
        )

    def clearance(self, traj: Trajectories) -> Tensor:
        """``[..., T, S, C]`` distance (m) between each arm sphere's and each capsule's surface."""
        return _all_pairs(*self._geometry(traj))

    def _geometry(self, traj: Trajectories) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
        """Sphere centres ``[..., T, S, 3]``, capsule ends ``a, b [..., T, C, 3]``, radii."""
        dtype = traj.robot.dtype
        centres = _sphere_centres(traj, self.spheres)
        joints = traj.human_positions()
        r_s = torch.tensor([r for _, r in self.spheres], dtype=dtype)
        r_c = torch.tensor([r for _, _, r in self.capsules], dtype=dtype)
        return centres, joints[..., self._ends[0], :], joints[..., self._ends[1], :], r_s, r_c

    def per_step(self, traj: Trajectories) -> Tensor:
        # the closest pair of each step, found without a graph from the features (which the
        # trajectories cache with theirs); only its distance enters the rows: the same value and
        # gradient as the max over all pairs, with a backward pass through one pair per step
        centres, a, b, r_s, r_c = self._geometry(traj)
        with torch.no_grad():
            closest = _all_pairs(centres, a, b, r_s, r_c).flatten(-2).argmin(dim=-1)
        spheres, capsules = closest // len(self.capsules), closest % len(self.capsules)
        gap = _point_segment_distance(
            _pick(centres, spheres), _pick(a, capsules), _pick(b, capsules)
        )
        return self.margin - (gap - r_s[spheres] - r_c[capsules])


def _all_pairs(centres: Tensor, a: Tensor, b: Tensor, r_s: Tensor, r_c: Tensor) -> Tensor:
    """``[..., T, S, C]`` surface distances of every sphere-capsule pair."""
    gap = _point_segment_distance(centres.unsqueeze(-2), a.unsqueeze(-3), b.unsqueeze(-3))
    return gap - r_s[:, None] - r_c


def _pick(v: Tensor, index: Tensor) -> Tensor:
    """``v [..., T, K, 3]`` at ``index [..., T]`` along K, broadcast: ``[..., T, 3]``."""
    batch = torch.broadcast_shapes(v.shape[:-2], index.shape)
    v = v.expand(*batch, *v.shape[-2:])
    return v.gather(-2, index.expand(batch)[..., None, None].expand(*batch, 1, 3))[..., 0, :]
