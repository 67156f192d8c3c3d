"""The MoGaze 21-joint human model: state layout, kinematic tree, segment offsets and torch FK.

State vector (66 numbers, the column order of MoGaze human files): base translation (m, world
frame) followed by 21 joints x three intrinsic XYZ Euler angles (rad). See
``shared/specs/mogaze_human.md``.
World frame: z up, the body's left is +x, the body faces -y at zero state.

Forward kinematics (the spec's definition, which the MJCF avatar of :mod:`hrc_envs.assets.human`
reproduces body for body): ``p_base = q[0:3]``, ``R_base = R_local(q[3:6])`` and for every other
joint ``j`` with parent ``p``: ``p_j = R_p · offset_j + p_p``, ``R_j = R_p · R_local(j)``, where
``R_local = Rx(a) · Ry(b) · Rz(c)`` of the joint's three angles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import torch

from hrc_envs.conventions import HUMAN_STATE_DIM
from hrc_envs.errors import InvalidInputError, UnknownNameError, closest, did_you_mean
from hrc_envs.kinematics.rotations import euler_xyz_to_matrix

__all__ = [
    "DEFAULT_OFFSETS",
    "FOOT_RADIUS",
    "JOINT_NAMES",
    "NUM_JOINTS",
    "OFFSET_KEYS",
    "PALM_FRACTION",
    "PALM_NAMES",
    "PARENTS",
    "STATE_DIM",
    "STATE_NAMES",
    "HumanFK",
    "HumanKinematics",
    "fixed_from_offsets",
    "joint_index",
    "offsets_from_fixed",
    "standing_state",
    "validate_offsets",
]

JOINT_NAMES: tuple[str, ...] = (
    "base", "pelvis", "torso", "neck", "head",
    "linnerShoulder", "lShoulder", "lElbow", "lWrist",
    "rinnerShoulder", "rShoulder", "rElbow", "rWrist",
    "lHip", "lKnee", "lAnkle", "lToe",
    "rHip", "rKnee", "rAnkle", "rToe",
)  # fmt: skip
"""The 21 joints in state order; joint ``j``'s Euler angles are state columns ``3+3j .. 5+3j``."""

PARENTS: tuple[int, ...] = (-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19)
"""Index of each joint's parent in :data:`JOINT_NAMES` (-1 for the base, child of the world)."""

STATE_NAMES: tuple[str, ...] = (
    "baseTransX",
    "baseTransY",
    "baseTransZ",
    *(f"{joint}Rot{axis}" for joint in JOINT_NAMES for axis in "XYZ"),
)
"""The 66 MoGaze state names in file order (``baseTransX`` ... ``rToeRotZ``)."""

STATE_DIM = HUMAN_STATE_DIM

NUM_JOINTS = len(JOINT_NAMES)

DEFAULT_OFFSETS: np.ndarray = np.array(
    [
        [0.000, 0.000, 0.000],  # base (its position is the state's translation)
        [0.000, 0.000, 0.074],  # pelvis
        [0.000, 0.000, 0.201],  # torso
        [0.000, 0.000, 0.234],  # neck
        [0.000, -0.018, 0.140],  # head
        [0.036, 0.000, 0.183],  # linnerShoulder
        [0.153, 0.000, 0.000],  # lShoulder
        [0.243, 0.000, 0.000],  # lElbow
        [0.267, -0.002, 0.000],  # lWrist
        [-0.036, 0.000, 0.183],  # rinnerShoulder
        [-0.153, 0.000, 0.000],  # rShoulder
        [-0.243, 0.000, 0.000],  # rElbow
        [-0.267, -0.002, 0.000],  # rWrist
        [0.090, 0.000, 0.000],  # lHip
        [0.000, 0.000, -0.383],  # lKnee
        [0.000, 0.000, -0.354],  # lAnkle
        [0.000, -0.135, -0.059],  # lToe
        [-0.090, 0.000, 0.000],  # rHip
        [0.000, 0.000, -0.383],  # rKnee
        [0.000, 0.000, -0.354],  # rAnkle
        [0.000, -0.135, -0.059],  # rToe
    ]
)
"""Segment vectors of one typical participant, ``[21, 3]`` in m, each in its parent's frame."""
DEFAULT_OFFSETS.setflags(write=False)

OFFSET_KEYS: tuple[str, ...] = (
    "pelvisTransZ",
    "torsoTransX", "torsoTransY", "torsoTransZ",
    "neckTransZ",
    "headTransY", "headTransZ",
    "linnerShoulderTransX", "linnerShoulderTransY", "linnerShoulderTransZ",
    "lShoulderTransX", "lElbowTransX",
    "lWristTransX", "lWristTransY", "lWristTransZ",
    "rinnerShoulderTransX", "rinnerShoulderTransY", "rinnerShoulderTransZ",
    "rShoulderTransX", "rElbowTransX",
    "rWristTransX", "rWristTransY", "rWristTransZ",
    "lHipTransX", "lKneeTransZ",
    "lAnkleTransX", "lAnkleTransY", "lAnkleTransZ",
    "lToeTransY", "lToeTransZ",
    "rHipTransX", "rKneeTransZ",
    "rAnkleTransX", "rAnkleTransY", "rAnkleTransZ",
    "rToeTransY", "rToeTransZ",
)  # fmt: skip
"""Offset components that humoro's URDF models as prismatic joints (the MoGaze ``keys_fixed``)."""

PALM_FRACTION: float = 0.30
"""Palm (hand centre) = wrist + R_wrist · (PALM_FRACTION × wrist offset): 30 % of a forearm beyond
the wrist, along the forearm when the wrist angles are 0."""

PALM_NAMES: tuple[str, str] = ("rPalm", "lPalm")
"""Order of the hands in :meth:`HumanKinematics.palm_positions` (and the avatar's palm sites)."""

FOOT_RADIUS: float = 0.035
"""Radius (m) of the avatar's ankle-to-toe foot capsules; :func:`standing_state` puts their lowest
point on the floor."""

_WRISTS = (JOINT_NAMES.index("rWrist"), JOINT_NAMES.index("lWrist"))
_FEET = tuple(JOINT_NAMES.index(n) for n in ("lAnkle", "lToe", "rAnkle", "rToe"))
_HEAD = JOINT_NAMES.index("head")
_AXES = "XYZ"


def _chain(joint: int) -> tuple[int, ...]:
    """Joint indices from the base down to ``joint`` (inclusive)."""
    chain = [joint]
    while PARENTS[chain[-1]] >= 0:
        chain.append(PARENTS[chain[-1]])
    return tuple(reversed(chain))


_HEAD_CHAIN = _chain(_HEAD)


def _levels() -> tuple[list[tuple[torch.Tensor, torch.Tensor]], torch.Tensor]:
    """Joints grouped by depth: per level (joint indices, parents' positions in level order), and
    the permutation from level order back to joint order."""
    depth = [0] * NUM_JOINTS
    for j in range(1, NUM_JOINTS):
        depth[j] = depth[PARENTS[j]] + 1
    order = [0]
    levels = []
    for d in range(1, max(depth) + 1):
        joints = [j for j in range(NUM_JOINTS) if depth[j] == d]
        parents_at = [order.index(PARENTS[j]) for j in joints]
        levels.append((torch.tensor(joints), torch.tensor(parents_at)))
        order += joints
    return levels, torch.tensor([order.index(j) for j in range(NUM_JOINTS)])


_LEVELS, _LEVEL_TO_JOINT = _levels()
_PARENT_INDEX = torch.tensor(PARENTS[1:])
_ANCESTORS = torch.tensor(
    [[1.0 if k in _chain(j)[1:] else 0.0 for k in range(1, NUM_JOINTS)] for j in range(NUM_JOINTS)],
    dtype=torch.float64,
)
"""``[21, 20]``: entry ``(j, k - 1)`` is 1 when non-base joint ``k`` is on the chain to ``j``."""


class HumanFK(NamedTuple):
    """Result of :meth:`HumanKinematics.forward`."""

    positions: torch.Tensor
    """``[..., 21, 3]`` joint centres in the world frame (m), in :data:`JOINT_NAMES` order."""
    rotations: torch.Tensor
    """``[..., 21, 3, 3]`` joint frames in the world frame (columns = the frame's axes)."""


def joint_index(name: str) -> int:
    """Index of a joint in :data:`JOINT_NAMES` (``"rWrist"`` -> 12).

    Raises:
        UnknownNameError: ``name`` is not a joint; the message suggests the closest names.
    """
    try:
        return JOINT_NAMES.index(name)
    except ValueError:
        raise UnknownNameError(
            f"{name!r} is not a MoGaze joint.{did_you_mean(name, JOINT_NAMES, 3)} "
            f"Valid joints: {', '.join(JOINT_NAMES)}"
        ) from None


def validate_offsets(offsets: Any) -> np.ndarray:
    """``offsets`` as a new float64 ``[21, 3]`` array (m), or an error saying what is wrong.

    Row 0 (the base) is unused: the base position is the state's translation.

    Raises:
        InvalidInputError: wrong shape, non-numeric or non-finite values.
    """
    if isinstance(offsets, torch.Tensor):
        offsets = offsets.detach().cpu().numpy()
    try:
        arr = np.array(offsets, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"offsets must be a [21, 3] array of numbers (m), got {type(offsets).__name__}"
        ) from exc
    if arr.shape != (NUM_JOINTS, 3):
        raise InvalidInputError(
            f"offsets must have shape [21, 3] (one segment vector per joint in JOINT_NAMES order), "
            f"got shape {list(arr.shape)}"
        )
    if not np.isfinite(arr).all():
        bad = sorted({JOINT_NAMES[i] for i in np.argwhere(~np.isfinite(arr))[:, 0]})
        raise InvalidInputError(f"offsets must be finite; NaN/inf in the rows of {bad}")
    return arr


def offsets_from_fixed(
    keys: Sequence[str | bytes],
    values: Sequence[float] | np.ndarray,
    *,
    fill_missing: bool = False,
    strict: bool = False,
) -> np.ndarray:
    """Segment offsets ``[21, 3]`` (m) from a MoGaze human file's ``keys_fixed``/``values_fixed``.

    Policy:

    - A key ``<joint>Trans<X|Y|Z>`` for a non-base joint sets that component of the joint's offset
      (signed, m). Components without a key are 0 (humoro's URDF has offset joints only for the
      non-zero components, e.g. ``pelvisTransZ``).
    - Keys that are state columns (``baseTransX``, ``lElbowRotY``, ...) are ignored: they vary per
      frame and are not part of the body shape. Any other unknown key is ignored too (the files may
      hold other constants), unless ``strict`` is true, which raises on it.
    - A joint with no key at all means the table is incomplete: raises, naming the joints and the
      keys that would have been valid, unless ``fill_missing`` is true, which takes those joints'
      offsets from :data:`DEFAULT_OFFSETS`.
    - A key given twice raises.

    Args:
        keys: the ``keys_fixed`` names (``bytes`` are decoded as UTF-8).
        values: the matching ``values_fixed`` numbers.
        fill_missing: take joints without keys from :data:`DEFAULT_OFFSETS` instead of raising.
        strict: raise on keys that are neither offset components nor state names.

    Raises:
        InvalidInputError: lengths differ, non-finite value, duplicate or (strict) unknown key,
            missing joints.
    """
    names = [k.decode("utf-8") if isinstance(k, bytes | np.bytes_) else str(k) for k in keys]
    vals = np.asarray(values, dtype=np.float64).reshape(-1)
    if len(names) != vals.shape[0]:
        raise InvalidInputError(
            f"keys_fixed and values_fixed must have the same length, got {len(names)} keys "
            f"and {vals.shape[0]} values"
        )
    offsets = np.zeros((NUM_JOINTS, 3))
    seen_joint = np.zeros(NUM_JOINTS, dtype=bool)
    seen_keys: set[str] = set()
    component = {
        f"{joint}Trans{axis}": (i, k)
        for i, joint in enumerate(JOINT_NAMES[1:], 1)
        for k, axis in enumerate(_AXES)
    }
    unknown = []
    for name, value in zip(names, vals, strict=True):
        if name in seen_keys:
            raise InvalidInputError(f"keys_fixed holds {name!r} twice")
        seen_keys.add(name)
        if name in component:
            if not math.isfinite(value):
                raise InvalidInputError(f"values_fixed for {name!r} is {value}, expected finite m")
            i, k = component[name]
            offsets[i, k] = value
            seen_joint[i] = True
        elif name not in STATE_NAMES:
            unknown.append(name)
    if strict and unknown:
        hints = []
        for name in unknown:
            close = closest(name, component)
            hints.append(f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise InvalidInputError(
            f"keys_fixed holds unknown keys {', '.join(hints)}; valid keys are "
            f"<joint>TransX/Y/Z for joints {', '.join(JOINT_NAMES[1:])}"
        )
    missing = [i for i in range(1, NUM_JOINTS) if not seen_joint[i]]
    if missing:
        if not fill_missing:
            prefixes = tuple(JOINT_NAMES[i] + "Trans" for i in missing)
            expected = [k for k in OFFSET_KEYS if k.startswith(prefixes)]
            raise InvalidInputError(
                f"keys_fixed has no offset for joints {[JOINT_NAMES[i] for i in missing]} "
                f"(expected keys such as {expected}); pass fill_missing=True to use "
                "DEFAULT_OFFSETS for them"
            )
        offsets[missing] = DEFAULT_OFFSETS[missing]
    return offsets


def fixed_from_offsets(offsets: Any) -> tuple[list[str], np.ndarray]:
    """``(keys_fixed, values_fixed)`` of ``offsets`` (the inverse of :func:`offsets_from_fixed`).

    Writes every key of :data:`OFFSET_KEYS` (humoro's offset joints) and, in addition, any non-zero
    component outside them, so reading the result back gives ``offsets`` exactly (row 0 aside).

    Args:
        offsets: ``[21, 3]`` segment vectors (m).

    Returns:
        The key names and a float64 array of the values (m).
    """
    arr = validate_offsets(offsets)
    keys = []
    for i, joint in enumerate(JOINT_NAMES[1:], 1):
        for k, axis in enumerate(_AXES):
            key = f"{joint}Trans{axis}"
            if key in OFFSET_KEYS or arr[i, k] != 0.0:
                keys.append(key)
    index = {f"{j}Trans{a}": (i, k) for i, j in enumerate(JOINT_NAMES) for k, a in enumerate(_AXES)}
    return keys, np.array([arr[index[k]] for k in keys], dtype=np.float64)


class HumanKinematics(torch.nn.Module):
    """Batched, differentiable forward kinematics of the MoGaze human.

    The segment offsets are a float64 buffer; each call uses them in the input's dtype and device.

    Args:
        offsets: ``[21, 3]`` segment vectors (m), each in its parent joint's frame, in
            :data:`JOINT_NAMES` order; ``None`` for :data:`DEFAULT_OFFSETS`. Row 0 is unused.
        validate: check inputs for NaN/inf on every call (one device sync). Shapes are always
            checked; turn this off inside ``torch.func`` transforms or a tight inner loop.

    Example:
        >>> fk = HumanKinematics()
        >>> positions, rotations = fk(torch.zeros(STATE_DIM))
        >>> positions.shape, rotations.shape
        (torch.Size([21, 3]), torch.Size([21, 3, 3]))
    """

    offsets: torch.Tensor
    _palm_local: torch.Tensor

    def __init__(self, offsets: Any = None, *, validate: bool = True) -> None:
        super().__init__()
        arr = DEFAULT_OFFSETS if offsets is None else validate_offsets(offsets)
        self.register_buffer("offsets", torch.tensor(arr, dtype=torch.float64), persistent=False)
        self.register_buffer(
            "_palm_local", PALM_FRACTION * self.offsets[list(_WRISTS)].clone(), persistent=False
        )
        self.validate = validate

    @classmethod
    def from_fixed(
        cls,
        keys: Sequence[str | bytes],
        values: Sequence[float] | np.ndarray,
        *,
        fill_missing: bool = False,
        strict: bool = False,
        validate: bool = True,
    ) -> HumanKinematics:
        """The model of one participant from ``keys_fixed``/``values_fixed`` (policy and
        arguments of :func:`offsets_from_fixed`)."""
        offsets = offsets_from_fixed(keys, values, fill_missing=fill_missing, strict=strict)
        return cls(offsets, validate=validate)

    def _check_state(self, q: Any, func: str) -> torch.Tensor:
        if not isinstance(q, torch.Tensor):
            try:
                q = torch.as_tensor(q)
            except (TypeError, ValueError, RuntimeError) as exc:
                raise InvalidInputError(
                    f"HumanKinematics.{func}: q must be a tensor of MoGaze states [..., 66], "
                    f"got {type(q).__name__}"
                ) from exc
        if not q.is_floating_point():
            if q.is_complex() or q.dtype == torch.bool:
                raise InvalidInputError(
                    f"HumanKinematics.{func}: q must hold real numbers, got dtype {q.dtype}"
                )
            q = q.to(torch.get_default_dtype())
        if q.ndim == 0 or q.shape[-1] != STATE_DIM:
            got = "a scalar" if q.ndim == 0 else f"{q.shape[-1]} (shape {list(q.shape)})"
            raise InvalidInputError(
                f"HumanKinematics.{func}: expected states of shape [..., 66] (STATE_NAMES), "
                f"last dimension is {got}"
            )
        if self.validate and not bool(torch.isfinite(q).all()):
            bad = (~torch.isfinite(q)).reshape(-1, STATE_DIM).any(dim=0).nonzero().flatten()
            names = [STATE_NAMES[int(i)] for i in bad[:5]]
            raise InvalidInputError(
                f"HumanKinematics.{func}: states must be finite; NaN/inf in columns {names}"
            )
        return q

    def forward(self, q: torch.Tensor) -> HumanFK:
        """Joint positions and frames of states ``q``.

        Args:
            q: ``[..., 66]`` MoGaze states (m, rad) in :data:`STATE_NAMES` order.

        Returns:
            :class:`HumanFK` ``(positions [..., 21, 3] m, rotations [..., 21, 3, 3])``.

        Raises:
            InvalidInputError: last dimension not 66, or (``validate``) NaN/inf values.
        """
        q = self._check_state(q, "forward")
        batch = q.shape[:-1]
        device = q.device
        local = euler_xyz_to_matrix(q[..., 3:].reshape(*batch, NUM_JOINTS, 3))
        # World frames level by level of the tree (6 steps), kept in level order, then reordered.
        world = local[..., :1, :, :]
        for joints, parents_at in _LEVELS:
            parent_rot = world.index_select(-3, parents_at.to(device))
            world = torch.cat((world, parent_rot @ local.index_select(-3, joints.to(device))), -3)
        rotations = world.index_select(-3, _LEVEL_TO_JOINT.to(device))
        # p_j = p_p + R_p offset_j, unrolled: p_j = p_base + sum over the chain of R_p offset_k.
        offsets = self.offsets[1:, :, None].to(dtype=q.dtype, device=device)
        steps = (rotations.index_select(-3, _PARENT_INDEX.to(device)) @ offsets)[..., 0]
        ancestors = _ANCESTORS.to(dtype=q.dtype, device=device)
        positions = q[..., None, :3] + torch.einsum("jk,...kd->...jd", ancestors, steps)
        return HumanFK(positions, rotations)

    def palms(self, positions: torch.Tensor, rotations: torch.Tensor) -> torch.Tensor:
        """Palm positions ``[..., 2, 3]`` (m; right, left as :data:`PALM_NAMES`) from FK results.

        Args:
            positions: ``[..., 21, 3]`` from :meth:`forward`.
            rotations: ``[..., 21, 3, 3]`` from :meth:`forward`.
        """
        if positions.shape[-2:] != (NUM_JOINTS, 3) or rotations.shape[-3:] != (NUM_JOINTS, 3, 3):
            raise InvalidInputError(
                "HumanKinematics.palms: expected positions [..., 21, 3] and rotations "
                f"[..., 21, 3, 3], got {list(positions.shape)} and {list(rotations.shape)}"
            )
        local = self._palm_local.to(dtype=positions.dtype, device=positions.device)
        wrists = list(_WRISTS)
        return positions[..., wrists, :] + (rotations[..., wrists, :, :] @ local[..., None])[..., 0]

    def palm_positions(self, q: torch.Tensor) -> torch.Tensor:
        """Palm positions ``[..., 2, 3]`` (m) of states ``q [..., 66]``: right, then left.

        Palm = wrist + R_wrist · (:data:`PALM_FRACTION` × wrist offset).
        """
        return self.palms(*self.forward(q))

    def head_forward(self, q: torch.Tensor) -> torch.Tensor:
        """Unit facing direction of the head, ``R_head · (0, -1, 0)``, ``[..., 3]`` (world frame).

        Only the base-to-head chain is evaluated.
        """
        q = self._check_state(q, "head_forward")
        chain = list(_HEAD_CHAIN)
        angles = q[..., 3:].reshape(*q.shape[:-1], NUM_JOINTS, 3)[..., chain, :]
        local = euler_xyz_to_matrix(angles)
        rot = local[..., 0, :, :]
        for k in range(1, len(chain)):
            rot = rot @ local[..., k, :, :]
        return -rot[..., :, 1]


def standing_state(
    x: float = 0.0, y: float = 0.0, yaw: float = 0.0, *, offsets: Any = None
) -> np.ndarray:
    """An upright standing state with the arms hanging down and the feet on the floor.

    All joint angles are 0 except ``rShoulderRotY = -π/2`` and ``lShoulderRotY = +π/2`` (arms
    down) and ``baseRotZ = yaw``. ``baseTransZ`` is chosen so that the lowest point of the foot
    capsules (ankle-to-toe, radius :data:`FOOT_RADIUS`) is at z = 0 for these offsets.

    Args:
        x: base position along world x (m).
        y: base position along world y (m).
        yaw: rotation about world z (rad); 0 faces -y, π/2 faces +x.
        offsets: ``[21, 3]`` segment vectors (m); ``None`` for :data:`DEFAULT_OFFSETS`.

    Returns:
        float64 ``[66]`` state in :data:`STATE_NAMES` order.
    """
    for name, value in (("x", x), ("y", y), ("yaw", yaw)):
        if not isinstance(value, int | float | np.floating | np.integer) or not math.isfinite(
            value
        ):
            raise InvalidInputError(
                f"standing_state: {name} must be a finite number, got {value!r}"
            )
    q = np.zeros(STATE_DIM)
    q[STATE_NAMES.index("rShoulderRotY")] = -math.pi / 2
    q[STATE_NAMES.index("lShoulderRotY")] = math.pi / 2
    fk = HumanKinematics(offsets)
    with torch.no_grad():
        positions = fk(torch.from_numpy(q)).positions.numpy()
    lowest = positions[list(_FEET), 2].min() - FOOT_RADIUS
    q[0], q[1], q[2] = x, y, -lowest
    q[STATE_NAMES.index("baseRotZ")] = yaw
    return q
