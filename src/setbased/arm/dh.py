"""Standard Denavit-Hartenberg chains of revolute joints (Section 4.1, Table 1).

Frame ``i`` (i = 1..n) is reached from frame ``i-1`` by the standard DH transform

    A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i),   theta_i = q_i + offset_i,

so joint ``i`` turns about the z axis of frame ``i-1``. Frame 0 is the base frame. A point on
"link i" is a point fixed in frame ``i`` (link 0 is the base, link n carries the end effector).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from setbased._validation import FloatArray, finite_array
from setbased.errors import InvalidParameterError

if TYPE_CHECKING:
    from setbased.arm.kinematics import ArmState

__all__ = ["DHChain", "dh_transform"]


def dh_transform(theta_rad: float, d_m: float, a_m: float, alpha_rad: float) -> FloatArray:
    """Homogeneous transform of one standard DH row.

    Args:
        theta_rad: Joint angle plus offset [rad].
        d_m: Offset along the previous z axis [m].
        a_m: Length along the new x axis [m].
        alpha_rad: Twist about the new x axis [rad].

    Returns:
        A_i, shape (4, 4).
    """
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, a_m * ct],
            [st, ct * ca, -ct * sa, a_m * st],
            [0.0, sa, ca, d_m],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True, eq=False)
class DHChain:
    """A serial chain of revolute joints in standard DH convention.

    Attributes:
        a_m: Link lengths a_i [m], shape (n,).
        alpha_rad: Link twists alpha_i [rad], shape (n,).
        d_m: Link offsets d_i [m], shape (n,).
        offset_rad: Joint angle offsets (theta_i = q_i + offset_i) [rad], shape (n,).
        name: Label for records and plots.
    """

    a_m: FloatArray
    alpha_rad: FloatArray
    d_m: FloatArray
    offset_rad: FloatArray
    name: str = "dh-chain"

    @classmethod
    def from_table(
        cls,
        *,
        a_m: ArrayLike,
        alpha_rad: ArrayLike,
        d_m: ArrayLike,
        offset_rad: ArrayLike | None = None,
        name: str = "dh-chain",
    ) -> DHChain:
        """Validated constructor: equal lengths, finite values, at least one joint.

        Raises:
            InvalidParameterError: mismatched lengths, NaN/inf, or an empty table.
        """
        a = finite_array("dh.a_m", a_m, (None,))
        n = a.shape[0]
        if n < 1:
            raise InvalidParameterError("dh.a_m", a_m, "must hold at least one joint")
        rows = {"dh.alpha_rad": alpha_rad, "dh.d_m": d_m}
        if offset_rad is not None:
            rows["dh.offset_rad"] = offset_rad
        checked: dict[str, FloatArray] = {}
        for field, value in rows.items():
            arr = finite_array(field, value, (None,))
            if arr.shape[0] != n:
                raise InvalidParameterError(
                    field, value, f"has {arr.shape[0]} entries but dh.a_m has {n}"
                )
            checked[field] = arr
        return cls(
            a_m=a,
            alpha_rad=checked["dh.alpha_rad"],
            d_m=checked["dh.d_m"],
            offset_rad=checked.get("dh.offset_rad", np.zeros(n)),
            name=name,
        )

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.a_m.shape[0])

    def check_q(self, q: ArrayLike, field: str = "q") -> FloatArray:
        """Return ``q`` as a finite (n,) array or raise :class:`InvalidParameterError`."""
        return finite_array(field, q, (self.n,))

    def frames(self, q: ArrayLike) -> FloatArray:
        """Poses of frames 0..n in the base frame, shape (n+1, 4, 4) (frame 0 = identity)."""
        qv = self.check_q(q)
        theta = (qv + self.offset_rad).tolist()
        a, alpha, d = self.a_m.tolist(), self.alpha_rad.tolist(), self.d_m.tolist()
        out = np.empty((self.n + 1, 4, 4))
        out[0] = np.eye(4)
        for i in range(self.n):
            np.matmul(out[i], dh_transform(theta[i], d[i], a[i], alpha[i]), out=out[i + 1])
        return out

    def forward_kinematics(self, q: ArrayLike) -> FloatArray:
        """End-effector pose T_0n in the base frame, shape (4, 4)."""
        pose: FloatArray = self.frames(q)[-1]
        return pose

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Geometric Jacobian of the end-effector origin, shape (6, n).

        Rows 0-2: linear velocity of the end-effector origin; rows 3-5: angular velocity;
        both in the base frame (eq. (2), (16)).
        """
        from setbased.arm.kinematics import ArmState

        return ArmState.compute(self, q).ee_jacobian

    def state(self, q: ArrayLike) -> ArmState:
        """The kinematics cache at ``q`` (see :class:`setbased.arm.kinematics.ArmState`)."""
        from setbased.arm.kinematics import ArmState

        return ArmState.compute(self, q)
