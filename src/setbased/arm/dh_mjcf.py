"""A serial revolute chain given by standard DH rows, as an MJCF string (for MuJoCo-based peers).

Used by the mink baseline (:mod:`setbased.baselines.arm`) and the ``bench --peer`` timing of
mink (:mod:`setbased.bench.peers`): both build the same robot as the DH chain they compare
against, so kinematics agree to rounding (tested).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

__all__ = ["dh_mjcf"]


def dh_mjcf(
    rows: Sequence[tuple[float, float, float, float]],
    *,
    world: str = "",
    ee: str = "",
    link_geoms: Mapping[int, str] | None = None,
    ranges_rad: Sequence[tuple[float, float]] | None = None,
    name: str = "dh",
) -> str:
    """An MJCF string of a serial revolute chain in standard DH convention.

    ``rows`` are ``(a_m, alpha_rad, d_m, offset_rad)`` per joint. Body ``link{i}`` carries hinge
    ``j{i}`` about its local z axis; frame i of the chain (``Rz(q + offset) Tz(d) Tx(a)
    Rx(alpha)``) is rigid with body ``link{i}``: the next body sits at ``Rz(offset) (a, 0, d)``
    with orientation ``Rz(offset) Rx(alpha)``; the end-effector body ``ee`` (site ``ee_site``)
    is frame n.

    Args:
        rows: The DH table.
        world: Extra MJCF elements in the worldbody (obstacles).
        ee: Extra elements in the end-effector body.
        link_geoms: Extra elements per frame index 1..n-1, placed in body ``link{k}``
            (positions there must already be expressed in that body's frame).
        ranges_rad: Joint ranges; default +-2 pi.
        name: Model name.
    """
    extra = dict(link_geoms or {})
    parts = [f'<mujoco model="{name}"><compiler angle="radian"/><worldbody>']
    parts.append(world)
    closing = []
    pos = "0 0 0"
    quat = "1 0 0 0"
    for i, (a, alpha, d, offset) in enumerate(rows):
        lo, hi = ranges_rad[i] if ranges_rad is not None else (-6.28, 6.28)
        parts.append(f'<body name="link{i + 1}" pos="{pos}" quat="{quat}">')
        parts.append(
            f'<joint name="j{i + 1}" type="hinge" axis="0 0 1" range="{lo} {hi}" limited="true"/>'
        )
        co, so = math.cos(offset), math.sin(offset)
        end = f"{a * co} {a * so} {d}" if offset else f"{a} 0 {d}"
        parts.append(
            f'<geom type="capsule" fromto="0 0 0 {end}" size="0.03" mass="1" '
            f'contype="0" conaffinity="0"/>'
        )
        parts.append(extra.get(i + 1, ""))
        pos = end
        ca, sa = math.cos(alpha / 2), math.sin(alpha / 2)
        if offset:  # q(Rz(offset)) * q(Rx(alpha))
            cz, sz = math.cos(offset / 2), math.sin(offset / 2)
            quat = f"{cz * ca} {cz * sa} {sz * sa} {sz * ca}"
        else:
            quat = f"{ca} {sa} 0 0"
        closing.append("</body>")
    parts.append(f'<body name="ee" pos="{pos}" quat="{quat}">')
    parts.append('<site name="ee_site" pos="0 0 0"/>')
    parts.append(ee)
    parts.append("</body>")
    parts.extend(closing)
    parts.append("</worldbody></mujoco>")
    return "".join(parts)
