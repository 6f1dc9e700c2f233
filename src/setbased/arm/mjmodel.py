"""Arm kinematics from a model file (MJCF or URDF), computed by MuJoCo (extension).

The paper describes its UR5 by a DH table (:mod:`setbased.arm.dh`). People bring their robots
as MJCF or URDF files; :class:`MjArm` loads either with the ``mujoco`` package (MuJoCo compiles
URDF itself), picks the controlled joints (hinge or slide, all of them by default) and gives
the arm tasks what they need:

* frame and site poses (``MjArmState.body_pose``, ``site_pose``),
* the Jacobian of any point fixed on any body (``point_jacobian``, MuJoCo's ``mj_jac``),
* joint position limits (the model's ``range``) and velocity limits (a URDF's
  ``<limit velocity=...>``, or the ``ctrlrange`` of a velocity actuator, else none).

Columns of every Jacobian are the controlled joints in model order; joints that are not
controlled (a gripper's fingers) stay at their ``qpos0``.

A state is computed once per control step (``MjArm.state(q)``: one ``mj_kinematics`` on the
arm's own ``MjData``) and shared by every task of that step. It is a view of that ``MjData``:
valid until the next ``state`` call. Point Jacobians come from the joint anchors and axes that
``mj_kinematics`` leaves (``MjArm.point_jacobians``, the compiled kernel of
:mod:`setbased.arm.mjkernel`; the same numbers as ``mj_jac`` to rounding);
``MjArm.jacobian_columns`` is ``mj_jac`` itself (the reference), and runs ``mj_comPos`` on its
first use after a ``state`` call.
"""

from __future__ import annotations

import logging
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from setbased._validation import FloatArray, finite_array
from setbased.arm import mjkernel
from setbased.errors import InvalidParameterError, SetbasedError

__all__ = ["MjArm", "MjArmState", "ModelLoadError", "Pose", "load_spec", "urdf_velocity_limits"]

log = logging.getLogger(__name__)


class ModelLoadError(SetbasedError):
    """A model file could not be read or compiled by MuJoCo.

    Args:
        path: The file (or ``"<xml>"``).
        problem: MuJoCo's message, on one line.
    """

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = " ".join(problem.split())
        super().__init__(f"model file {path}: {self.problem}")


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:  # pragma: no cover - mujoco is a dependency of this module
        raise SetbasedError("model-file arms need mujoco: pip install mujoco") from None
    return mujoco


def _urdf_text(path: Path) -> str:
    """A URDF prepared for MuJoCo: visuals dropped, ``package://`` mesh paths made absolute.

    ``package://NAME/rest`` is looked up from the file's directory upwards (the first parent
    that has ``rest`` below ``NAME``'s location), which covers ROS-style description packages.
    """
    text = path.read_text()
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)

    def resolve(match: re.Match[str]) -> str:
        rest = match.group(2)
        for parent in path.resolve().parents:
            for candidate in (parent / rest, parent / match.group(1) / rest):
                if candidate.is_file():
                    return str(candidate)
        return match.group(0)

    text = re.sub(r"package://([^/\"']+)/([^\"']+)", resolve, text)
    if "<mujoco>" not in text:
        text = re.sub(
            r"(<robot\b[^>]*>)",
            r'\1<mujoco><compiler strippath="false" fusestatic="false"/></mujoco>',
            text,
            count=1,
        )
    return text


def load_spec(path: str | Path | None = None, *, xml: str | None = None) -> Any:
    """Parse an MJCF or URDF file (or an MJCF string) into a ``mujoco.MjSpec``.

    Raises:
        ModelLoadError: the file is missing or MuJoCo cannot parse it.
    """
    mujoco = _mujoco()
    if (path is None) == (xml is None):
        raise InvalidParameterError("path", path, "give exactly one of path and xml")
    try:
        if xml is not None:
            return mujoco.MjSpec.from_string(xml)
        file = Path(path)  # type: ignore[arg-type]
        if not file.is_file():
            raise ModelLoadError(str(path), "no such file")
        if file.suffix.lower() not in (".xml", ".urdf"):  # else MuJoCo prints a warning
            raise ModelLoadError(str(path), "not an MJCF (.xml) or URDF (.urdf) file")
        if file.suffix.lower() == ".urdf":
            spec = mujoco.MjSpec.from_string(_urdf_text(file))
            spec.meshdir = str(file.parent)
            return spec
        return mujoco.MjSpec.from_file(str(file))
    except ValueError as exc:
        raise ModelLoadError(str(path or "<xml>"), str(exc)) from None


def urdf_velocity_limits(path: Path) -> dict[str, float]:
    """Joint name -> ``<limit velocity>`` [rad/s or m/s] of a URDF (joints that give one)."""
    out: dict[str, float] = {}
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelLoadError(str(path), str(exc)) from None
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and "velocity" in limit.attrib and joint.get("name"):
            out[str(joint.get("name"))] = float(limit.attrib["velocity"])
    return out


@dataclass(frozen=True)
class Pose:
    """A frame's pose in the world frame.

    Attributes:
        position_m: Origin [m], shape (3,).
        rotation: Rotation matrix (columns are the frame's axes), shape (3, 3).
    """

    position_m: FloatArray
    rotation: FloatArray

    def matrix(self) -> FloatArray:
        """The homogeneous transform, shape (4, 4)."""
        out = np.eye(4)
        out[:3, :3] = self.rotation
        out[:3, 3] = self.position_m
        return out


class MjArm:
    """A manipulator loaded into MuJoCo: kinematics and limits of its controlled joints.

    Args:
        model: A compiled ``mujoco.MjModel``.
        joints: Names of the controlled joints (hinge or slide), in column order; None = every
            hinge and slide joint of the model.
        velocity_limits_rps: Joint name -> speed limit [rad/s]; joints not given take the
            ``ctrlrange`` of a velocity actuator on them, if any.
        name: Label.

    Raises:
        InvalidParameterError: an unknown or unsupported joint name.
    """

    def __init__(
        self,
        model: Any,
        *,
        joints: list[str] | None = None,
        velocity_limits_rps: dict[str, float] | None = None,
        name: str = "mj-arm",
    ) -> None:
        mujoco = _mujoco()
        self.mujoco = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.name = name
        hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
        if joints is None:
            ids = [j for j in range(model.njnt) if model.jnt_type[j] in (hinge, slide)]
        else:
            ids = []
            for jname in joints:
                j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, jname)
                if j < 0:
                    raise InvalidParameterError("joints", jname, "no such joint in the model")
                if model.jnt_type[j] not in (hinge, slide):
                    raise InvalidParameterError("joints", jname, "must be a hinge or slide joint")
                ids.append(j)
        if not ids:
            raise InvalidParameterError("joints", joints, "the model has no hinge or slide joint")
        self.joint_ids: NDArray[np.int64] = np.array(ids, dtype=np.int64)
        self.joint_names = tuple(str(model.joint(j).name) for j in ids)
        self.qpos_adr: NDArray[np.int64] = np.array(model.jnt_qposadr[ids], dtype=np.int64)
        self.dof_adr: NDArray[np.int64] = np.array(model.jnt_dofadr[ids], dtype=np.int64)
        self.n = len(ids)
        self.qpos0: FloatArray = np.array(model.qpos0, dtype=np.float64)
        lower = np.full(self.n, -np.inf)
        upper = np.full(self.n, np.inf)
        for k, j in enumerate(ids):
            if model.jnt_limited[j]:
                lower[k], upper[k] = model.jnt_range[j]
        self.lower_rad: FloatArray = lower
        self.upper_rad: FloatArray = upper
        speed = np.full(self.n, np.inf)
        given = velocity_limits_rps or {}
        for a in range(model.nu):
            if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
                continue
            joint = int(model.actuator_trnid[a, 0])
            velocity_servo = (
                model.actuator_biasprm[a, 2] != 0.0 and model.actuator_biasprm[a, 1] == 0
            )
            if joint in ids and velocity_servo and model.actuator_ctrllimited[a]:
                speed[ids.index(joint)] = float(np.max(np.abs(model.actuator_ctrlrange[a])))
        for jname, limit in given.items():
            if jname in self.joint_names:
                speed[self.joint_names.index(jname)] = float(limit)
        self.speed_limits_rps: FloatArray = speed
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._com_valid = False
        # the hot path's views of MjData (its buffers never move) and kernel inputs
        self.kinds: NDArray[np.int64] = np.array(
            [mjkernel.HINGE if model.jnt_type[j] == hinge else mjkernel.SLIDE for j in ids],
            dtype=np.int64,
        )
        self.moves: NDArray[np.bool_] = self._moves_matrix()
        self.qpos_view: FloatArray = self.data.qpos
        self.xanchor_view: FloatArray = self.data.xanchor
        self.xaxis_view: FloatArray = self.data.xaxis
        self._anchor = np.zeros((self.n, 3))
        self._axis = np.zeros((self.n, 3))
        self._one_body = np.zeros(1, dtype=np.int64)
        self._one_point = np.zeros((1, 3))

    def _moves_matrix(self) -> NDArray[np.bool_]:
        """``moves[b, k]``: controlled joint k sits on body b or one of its ancestors."""
        m = self.model
        out = np.zeros((m.nbody, self.n), dtype=np.bool_)
        owner = [int(m.jnt_bodyid[j]) for j in self.joint_ids]
        for b in range(1, m.nbody):
            cur = b
            while cur > 0:
                for k, body in enumerate(owner):
                    if body == cur:
                        out[b, k] = True
                cur = int(m.body_parentid[cur])
        return out

    @classmethod
    def from_file(
        cls, path: str | Path, *, joints: list[str] | None = None, name: str | None = None
    ) -> MjArm:
        """Load an MJCF (``.xml``) or URDF (``.urdf``) file.

        Raises:
            ModelLoadError: the file does not load.
        """
        file = Path(path)
        spec = load_spec(file)
        try:
            model = spec.compile()
        except ValueError as exc:
            raise ModelLoadError(str(path), str(exc)) from None
        limits = urdf_velocity_limits(file) if file.suffix.lower() == ".urdf" else None
        return cls(model, joints=joints, velocity_limits_rps=limits, name=name or file.stem)

    # --- names -----------------------------------------------------------------------------

    def body_id(self, name: str, *, field: str = "body") -> int:
        """Index of a body by name. Raises :class:`InvalidParameterError` if absent."""
        return self._id(self.mujoco.mjtObj.mjOBJ_BODY, name, field, "body")

    def site_id(self, name: str, *, field: str = "site") -> int:
        """Index of a site by name. Raises :class:`InvalidParameterError` if absent."""
        return self._id(self.mujoco.mjtObj.mjOBJ_SITE, name, field, "site")

    def geom_id(self, name: str, *, field: str = "geom") -> int:
        """Index of a geom by name. Raises :class:`InvalidParameterError` if absent."""
        return self._id(self.mujoco.mjtObj.mjOBJ_GEOM, name, field, "geom")

    def _id(self, kind: Any, name: str, field: str, label: str) -> int:
        index = int(self.mujoco.mj_name2id(self.model, kind, name))
        if index < 0:
            raise InvalidParameterError(field, name, f"no {label} of that name in the model")
        return index

    def geom_label(self, geom: int) -> str:
        """A geom's name, or ``body/index`` for an unnamed geom."""
        name = self.model.geom(geom).name
        if name:
            return str(name)
        body = int(self.model.geom_bodyid[geom])
        first = int(self.model.body_geomadr[body])
        return f"{self.model.body(body).name}/{geom - first}"

    def moving_bodies(self) -> NDArray[np.bool_]:
        """Per body: True when a controlled joint moves it, shape (nbody,)."""
        m = self.model
        moved = np.zeros(m.nbody, dtype=np.bool_)
        owners = set(int(b) for b in m.jnt_bodyid[self.joint_ids])
        for b in range(1, m.nbody):
            chain, cur = False, b
            while cur > 0:
                if cur in owners:
                    chain = True
                    break
                cur = int(m.body_parentid[cur])
            moved[b] = chain
        return moved

    # --- configurations ----------------------------------------------------------------------

    def check_q(self, q: ArrayLike, field: str = "q") -> FloatArray:
        """Return ``q`` as a finite (n,) array or raise :class:`InvalidParameterError`."""
        return finite_array(field, q, (self.n,))

    def qpos(self, q: ArrayLike) -> FloatArray:
        """The model's full ``qpos`` for controlled joints at ``q`` (others at ``qpos0``)."""
        out: FloatArray = self.qpos0.copy()
        out[self.qpos_adr] = self.check_q(q)
        return out

    def state(self, q: ArrayLike, *, mocap_pos_m: FloatArray | None = None) -> MjArmState:
        """Forward kinematics at ``q`` [rad], shape (n,) (one ``mj_kinematics``).

        Args:
            q: Controlled joint positions.
            mocap_pos_m: Positions of the model's mocap bodies [m], shape (nmocap, 3)
                (moving obstacles); None keeps the current ones.
        """
        qv = self.check_q(q)
        return self.state_unchecked(qv, mocap_pos_m=mocap_pos_m)

    def state_unchecked(
        self, q: FloatArray, *, mocap_pos_m: FloatArray | None = None
    ) -> MjArmState:
        """:meth:`state` without the check of ``q`` (a float64 (n,) array the caller checked
        or will check: the controller's screen kernel refuses a non-finite ``q``)."""
        qpos = self.qpos_view
        qpos[:] = self.qpos0
        qpos[self.qpos_adr] = q
        if mocap_pos_m is not None:
            self.data.mocap_pos[:] = mocap_pos_m
        self.mujoco.mj_kinematics(self.model, self.data)
        self._com_valid = False
        return MjArmState(arm=self, q=q)

    def jacobian_columns(self, body: int, point_m: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Linear and angular Jacobians of a world point fixed on ``body``, shape (3, n) each,
        by ``mj_jac`` (the reference of :meth:`point_jacobians`).

        Reads the arm's ``MjData`` as left by the last :meth:`state` call.
        """
        if not self._com_valid:
            self.mujoco.mj_comPos(self.model, self.data)
            self._com_valid = True
        self.mujoco.mj_jac(self.model, self.data, self._jacp, self._jacr, point_m, body)
        return self._jacp[:, self.dof_adr].copy(), self._jacr[:, self.dof_adr].copy()

    def point_jacobians(
        self, bodies: NDArray[np.int64], points_m: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Linear and angular Jacobians of world points fixed on bodies, (k, 3, n) each.

        The compiled :func:`~setbased.arm.mjkernel.point_jacobians` (hinge: axis x (p -
        anchor), slide: axis) over the controlled joints; reads the arm's ``MjData`` as left
        by the last :meth:`state` call.

        Args:
            bodies: Body of each point, shape (k,).
            points_m: World points [m], shape (k, 3).
        """
        b = np.ascontiguousarray(bodies, dtype=np.int64)
        p = np.ascontiguousarray(points_m, dtype=np.float64)
        if b.ndim != 1 or p.shape != (b.shape[0], 3):
            raise InvalidParameterError("points_m", p.shape, "must be (k, 3) for k bodies")
        if b.size and (b.min() < 0 or b.max() >= self.model.nbody):
            raise InvalidParameterError("bodies", b.tolist(), "must be body indices")
        jacp = np.empty((b.shape[0], 3, self.n))
        jacr = np.empty((b.shape[0], 3, self.n))
        mjkernel.point_jacobians(
            self.xanchor_view,
            self.xaxis_view,
            self.joint_ids,
            self.kinds,
            self.moves,
            b,
            p,
            jacp,
            jacr,
            self._anchor,
            self._axis,
        )
        return jacp, jacr

    def _point_jacobian(self, body: int, point_m: FloatArray) -> tuple[FloatArray, FloatArray]:
        """One point's :meth:`point_jacobians`, shape (3, n) each (no argument checks)."""
        self._one_body[0] = body
        self._one_point[0] = point_m
        jacp = np.empty((1, 3, self.n))
        jacr = np.empty((1, 3, self.n))
        mjkernel.point_jacobians(
            self.xanchor_view,
            self.xaxis_view,
            self.joint_ids,
            self.kinds,
            self.moves,
            self._one_body,
            self._one_point,
            jacp,
            jacr,
            self._anchor,
            self._axis,
        )
        return jacp[0], jacr[0]


@dataclass(frozen=True, eq=False)
class MjArmState:
    """The kinematics of one control step (a view of the arm's ``MjData``).

    Attributes:
        arm: The arm.
        q: Controlled joint positions [rad], shape (n,).
    """

    arm: MjArm
    q: FloatArray
    _site_jacobians: dict[int, tuple[FloatArray, FloatArray]] = field(
        default_factory=dict, repr=False, init=False
    )

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return self.arm.n

    def body_pose(self, body: int) -> Pose:
        """World pose of a body frame."""
        d = self.arm.data
        return Pose(d.xpos[body].copy(), d.xmat[body].reshape(3, 3).copy())

    def site_pose(self, site: int) -> Pose:
        """World pose of a site frame."""
        d = self.arm.data
        return Pose(d.site_xpos[site].copy(), d.site_xmat[site].reshape(3, 3).copy())

    def point_on_body(self, body: int, offset_m: FloatArray) -> FloatArray:
        """World position of a point given in a body's frame [m], shape (3,)."""
        pose = self.body_pose(body)
        out: FloatArray = pose.rotation @ offset_m + pose.position_m
        return out

    def site_position(self, site: int) -> FloatArray:
        """World position of a site frame [m], shape (3,)."""
        out: FloatArray = self.arm.data.site_xpos[site].copy()
        return out

    def site_axis(self, site: int) -> FloatArray:
        """World direction of a site frame's z axis, shape (3,)."""
        out: FloatArray = self.arm.data.site_xmat[site][[2, 5, 8]]
        return out

    def point_jacobian(self, body: int, point_m: FloatArray) -> FloatArray:
        """Linear-velocity Jacobian of a world point fixed on ``body``, shape (3, n)."""
        bodies = np.array([body], dtype=np.int64)
        jacp = self.arm.point_jacobians(bodies, np.asarray(point_m, dtype=np.float64).reshape(1, 3))
        out: FloatArray = jacp[0][0]
        return out

    def site_jacobian(self, site: int) -> tuple[FloatArray, FloatArray]:
        """Linear and angular Jacobians of a site, shape (3, n) each (world frame).

        Computed once per state (the position and axis tasks share it); do not modify.
        """
        cached = self._site_jacobians.get(site)
        if cached is None:
            arm = self.arm
            body = int(arm.model.site_bodyid[site])
            cached = arm._point_jacobian(body, arm.data.site_xpos[site])
            self._site_jacobians[site] = cached
        return cached
