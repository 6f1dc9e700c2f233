"""Robot models the project generates itself (MJCF strings), and the Panda of
``example-robot-data`` (extension).

* ``ur5``: the paper's Table 1 UR5, body frames equal to the DH frames, capsule links.
* ``arm7``: a 7-DOF arm of Panda-like proportions (shoulder 0.333 m, upper arm 0.316 m,
  forearm 0.384 m, hand 0.107 m) with alternating roll/pitch joints and capsule links,
  written for this project (no download).
* ``panda``: the Franka Panda URDF from the ``example-robot-data`` package
  (``pip install "setbased[panda]"``), its collision meshes loaded by MuJoCo.

Every generated model has the site ``ee`` at the flange, no actuators (the physics plant adds
its servos) and no obstacles (scenarios add them).
"""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

from setbased.arm.ur5 import UR5_PRESETS
from setbased.errors import InvalidParameterError, SetbasedError

__all__ = ["GENERATED_MODELS", "arm7_mjcf", "generated_mjcf", "panda_urdf_path", "ur5_mjcf"]

_UR5_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
#: Capsule radius of each UR5 link [m] (shoulder, upper arm, forearm, three wrist links).
_UR5_RADII = (0.06, 0.05, 0.04, 0.04, 0.04, 0.035)
#: Link masses [kg] (the UR5's 18.4 kg spread over the links).
_UR5_MASSES = (3.7, 8.4, 2.3, 1.2, 1.2, 0.2)


def ur5_mjcf(preset: str = "paper") -> str:
    """The UR5 of Table 1 as MJCF: body ``link{i}`` carries joint ``joint{i}`` (its frame is
    DH frame i-1 turned by q_i), body ``frame{i}`` is DH frame i (i = 1..6), site ``ee`` is
    the DH end-effector frame; site ``frame{i}`` marks each DH frame.

    The next body sits at ``(a_i, 0, d_i)`` in body ``link{i}``, rotated by alpha_i about x
    (A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), Section 4.1).
    """
    if preset not in UR5_PRESETS:
        raise InvalidParameterError("preset", preset, f"must be one of {sorted(UR5_PRESETS)}")
    a_m, d_m = UR5_PRESETS[preset]
    parts = [
        f'<mujoco model="ur5-{preset}"><compiler angle="radian" autolimits="true"/>',
        '<option timestep="0.002" integrator="implicitfast"/>',
        '<default><geom contype="1" conaffinity="1" friction="0.5"/>'
        '<joint damping="2.0" armature="0.1"/></default>',
        '<worldbody><site name="frame0" pos="0 0 0"/>',
        '<geom name="base" type="cylinder" size="0.07 0.02" pos="0 0 0.02" mass="4"/>',
    ]
    closing: list[str] = []
    for i in range(6):
        a, d, alpha = a_m[i], d_m[i], _UR5_ALPHA[i]
        r = _UR5_RADII[i]
        parts.append(f'<body name="link{i + 1}">')
        parts.append(
            f'<joint name="joint{i + 1}" type="hinge" axis="0 0 1" '
            f'range="{-2 * math.pi:.9f} {2 * math.pi:.9f}"/>'
        )
        if abs(a) + abs(d) > 1e-9:
            parts.append(
                f'<geom name="link{i + 1}" type="capsule" fromto="0 0 0 {a} 0 {d}" size="{r}" '
                f'mass="{_UR5_MASSES[i]}"/>'
            )
        else:
            parts.append(
                f'<geom name="link{i + 1}" type="sphere" size="{r}" mass="{_UR5_MASSES[i]}"/>'
            )
        quat = f"{math.cos(alpha / 2):.17g} {math.sin(alpha / 2):.17g} 0 0"
        parts.append(f'<body name="frame{i + 1}" pos="{a} 0 {d}" quat="{quat}">')
        parts.append(f'<site name="frame{i + 1}"/>')
        closing.append("</body></body>")
    parts.append('<site name="ee"/>')
    parts.append('<geom name="tool" type="cylinder" size="0.035 0.02" pos="0 0 0.02" mass="0.1"/>')
    parts.extend(closing)
    parts.append("</worldbody></mujoco>")
    return "".join(parts)


#: (body name, joint axis, position in the parent body [m], capsule end [m], radius [m], mass)
_ARM7 = (
    ("link1", "0 0 1", "0 0 0.333", "0 0 -0.2", 0.065, 4.0),
    ("link2", "0 1 0", "0 0 0", "0 0 0.316", 0.06, 4.0),
    ("link3", "0 0 1", "0 0 0.316", "0 0 0.0", 0.055, 3.0),
    ("link4", "0 1 0", "0 0 0", "0 0 0.384", 0.05, 2.5),
    ("link5", "0 0 1", "0 0 0.384", "0 0 0.0", 0.045, 1.5),
    ("link6", "0 1 0", "0 0 0", "0 0 0.107", 0.045, 1.0),
    ("link7", "0 0 1", "0 0 0.107", "0 0 0.06", 0.04, 0.5),
)
#: Joint ranges of the 7-DOF arm [rad] (Panda-like).
ARM7_RANGES_RAD = (
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-2.9, 2.9),
    (-2.8973, 2.8973),
    (-2.9, 2.9),
    (-2.8973, 2.8973),
)


def arm7_mjcf() -> str:
    """A 7-DOF arm as MJCF (see the module docstring); site ``ee`` at the flange tip.

    Joints ``joint1`` .. ``joint7`` alternate between roll (z) and pitch (y) axes; link 4's
    elbow and wrist pitch turn +-2.9 rad.
    """
    parts = [
        '<mujoco model="arm7"><compiler angle="radian" autolimits="true"/>',
        '<option timestep="0.002" integrator="implicitfast"/>',
        '<default><geom contype="1" conaffinity="1" friction="0.5"/>'
        '<joint damping="2.0" armature="0.1"/></default>',
        "<worldbody>",
        '<geom name="base" type="cylinder" size="0.09 0.03" pos="0 0 0.03" mass="5"/>',
    ]
    for (name, axis, pos, end, r, mass), (lo, hi) in zip(_ARM7, ARM7_RANGES_RAD):
        parts.append(f'<body name="{name}" pos="{pos}">')
        parts.append(
            f'<joint name="joint{name[-1]}" type="hinge" axis="{axis}" range="{lo} {hi}"/>'
        )
        if end == "0 0 0.0":  # a roll joint right at the previous link's end: a ball
            parts.append(f'<geom name="{name}" type="sphere" size="{r}" mass="{mass}"/>')
        else:
            parts.append(
                f'<geom name="{name}" type="capsule" fromto="0 0 0 {end}" size="{r}" '
                f'mass="{mass}"/>'
            )
    parts.append('<site name="ee" pos="0 0 0.06"/>')
    parts.extend("</body>" for _ in _ARM7)
    parts.append("</worldbody></mujoco>")
    return "".join(parts)


#: Velocity limits of the 7-DOF arm [rad/s] (the Panda's).
ARM7_SPEED_LIMITS_RPS = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)

#: Generated model name -> MJCF builder.
GENERATED_MODELS = {"ur5": ur5_mjcf, "arm7": arm7_mjcf}


def generated_mjcf(name: str) -> str:
    """The MJCF text of a generated model (``ur5`` or ``arm7``)."""
    if name not in GENERATED_MODELS:
        raise InvalidParameterError(
            "model.name", name, f"must be one of {sorted(GENERATED_MODELS)}"
        )
    return GENERATED_MODELS[name]()


def panda_urdf_path() -> Path:
    """The Panda URDF of the ``example-robot-data`` package.

    Raises:
        SetbasedError: the package is not installed (says which extra to install).
    """
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise SetbasedError(
            "the Panda model needs example-robot-data: pip install 'setbased[panda]'"
        ) from None
    for file in files:
        if str(file).endswith("panda_description/urdf/panda.urdf"):
            return Path(str(file.locate()))
    raise SetbasedError(
        "example-robot-data is installed but has no panda_description/urdf/panda.urdf"
    )
