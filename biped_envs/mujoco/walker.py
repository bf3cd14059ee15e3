"""``MujocoWalker``: a compiled MuJoCo walker seen through the project's conventions (docs/conventions.md).

It is the adapter the MuJoCo envs use: it puts the walker in an analytic gait state, applies the project's
torques, steps one control period, and reads back the gait state, the foot contacts, the ZMP, heel strikes and
the actuators' positive work.

Angles. Every hinge axis is +y, and a positive rotation about +y pitches a leg's hip end forward about its
foot: the sense in which the project's leg angles grow. A leg's angle is the pitch of the line from its foot
(ankle) to the hip, measured from the ground normal (world z; a slope rotates gravity, not the floor): ``rooty``
for leg a, ``rooty + hip`` for leg b, and for knee walkers the direction of the thigh-shank chain's
ankle-to-hip line.

Torques (project convention → MuJoCo). A project torque acts on a leg, positive in the sense leg angles grow;
a MuJoCo hinge force ``u`` acts ``+u`` on the hinge's child body and ``-u`` on its parent. Hence:

- ``hip`` (on the swing leg, its reaction on the stance leg) drives the ``hip`` motor (on leg b from leg a):
  ``+hip`` while leg b swings, ``-hip`` while leg a swings.
- ``stance_ankle`` and ``trailing_ankle`` (on a leg from its foot) drive ``ankle_<side>`` actuators with gain -1
  (the foot is the hinge's child), so their ctrl is the project torque. The compass twin has no ankle hinge:
  its ankle torque is a torque from the ground on the leg body (``xfrc_applied``), the couple the analytic
  model applies at a point foot.
- ``stance_knee`` and ``swing_knee`` (on a shank from its thigh, positive flexing) drive ``knee_<side>``, gain +1.
- ``torso`` (on the torso from the stance thigh, positive pitching it forward) drives the ``torso`` motor, whose
  reaction falls on thigh a; while leg b stands, ``-torso`` is added to the hip motor to move that reaction
  onto thigh b.

An ankle torque acts only while its foot is on the ground (for the trailing ankle: the convention's double
support). A foot in the air is held parallel to the ground by a critically damped servo on its ankle (natural
frequency 100 rad/s for the foot's own inertia), the role of the analytic model's massless swing foot, so that it
lands flat. Its target leads the shank's pitch by the servo's lag and by half a control step, and the gravity moment
of the foot (its centre of mass is mid-sole, off the ankle) is fed forward: without these the footed walker's foot
lagged its passive swing by up to 0.041 rad and landed toe-down; with them by 0.004 rad.

Foot scuffing (``ignore_scuffing``; on by default for the straight-legged compass and footed walkers, as in the
analytic model, thesis §3.4.1). A straight swing leg is longer than the hip's height at mid-swing: on the 3°
passive gait the analytic swing foot passes up to 3.6 mm below the ground for 0.09 s before it passes the stance
foot. The swing foot's contact geoms are therefore switched off (``geom_contype = geom_conaffinity = 0``) from the
first control step it is seen off the ground behind the stance foot, and on again at the first control step it
is both ahead of the stance foot and wholly above the ground; the analytic passive swing foot then stays above
the ground for 0.43 s until the heel strike, so checking once per control step suffices. A walker rolling back
(the hip behind the stance foot, moving backward) keeps them on, or has them switched on again while the foot is
above the ground: it lands on that foot, as the analytic walker's back landing does. Knee walkers clear the ground
by flexing the knee and always collide.

Heel strike: a swing foot that was off the ground at the previous control step touches it ahead of the stance
foot; it becomes the stance foot (in double support the leading leg is the stance leg). The stance leg is also
handed over, without a heel strike, when only the swing foot is on the ground. The compass twin's trailing foot
leaves the ground at the impact, the analytic heel strike's assumption: in a control step where the swing foot
may land, the physics steps one timestep at a time and the trailing foot's contact is switched off in the step
the swing foot lands. Left on, that foot, sliding forward at 0.7 m/s as it lifts, would draw a normal force from
MuJoCo's soft elliptic friction cone for a few milliseconds and brake the swing leg.

Positive work: motors hold their torque through a control step, so their work over it is exactly ``τ·Δq``;
``step_positive_work`` sums ``max(0, τ·Δq)`` over the actuators (and the compass twin's ground couples), which
equals ``Σ ∫ max(0, τ·ω) dt`` unless a joint reverses within the step. The levelling servo's force varies within
a step and is taken at its end; it moves a foot in the air, whose work is small.

Contact forces and positions are those of MuJoCo's last kinematics pass, one physics timestep (2 ms) before the
state that ``gait_state`` reads, as in Gymnasium's MuJoCo envs.

Rendering needs an OpenGL context: set ``MUJOCO_GL=egl`` before importing mujoco when no display is present.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional

import mujoco
import numpy as np

from biped_envs.mujoco.models import CONTACT_RADIUS, DEFAULT_TIMESTEP, WalkerParams, build_model, make_params

GRAVITY = 9.81
#: Natural frequency (rad/s) of the servo that levels a foot in the air: fast against a step (0.7 s), and
#: 0.2 rad per 2 ms timestep, well inside the integrator's stability limit.
SWING_FOOT_SERVO_FREQUENCY = 100.0
#: A point of the ZMP this far (m) beyond the contact points still counts as inside the support polygon.
SUPPORT_TOLERANCE = 1e-6
#: Depth (m) the stance foot starts below the ground: a contact at exactly zero distance can round either way
#: in MuJoCo's collision test.
INITIAL_SINK = 1e-9
_SIDES = ("a", "b")
_TORQUES = ("hip", "stance_ankle", "trailing_ankle", "stance_knee", "swing_knee", "torso")


class FootContact(NamedTuple):
    """Ground reaction on one foot, summed over its contacts, in the slope frame."""

    in_contact: bool
    normal_force: float  #: N, along the ground normal, on the foot
    tangential_force: float  #: N, along the ground (x), on the foot
    cop_x: float  #: m, centre of pressure of the foot's contacts (NaN in the air)
    slip_speed: float  #: m/s, fastest tangential speed of the foot's points in contact
    support: tuple[float, float]  #: m, (min, max) x of the foot's contact points (NaN in the air)


_IN_THE_AIR = FootContact(False, 0.0, 0.0, math.nan, 0.0, (math.nan, math.nan))


class MujocoWalker:
    """A MuJoCo walker in the project's gait-state, torque and contact conventions (module docstring).

    Args:
        kind: ``"compass"``, ``"footed"``, ``"knee"`` or ``"torso"`` (see :mod:`biped_envs.mujoco.models`).
        params: the kind's parameter dataclass; omit it to build one from ``param_kwargs``.
        slope: ground slope γ (rad), positive downhill in the walking direction.
        control_dt: control period (s), a whole number of physics timesteps.
        timestep: physics timestep (s).
        ignore_scuffing: switch the swing foot's contacts off through mid-swing; default True for the
            straight-legged kinds, False for the knee walkers.
        **param_kwargs: parameters of the kind's dataclass, e.g. ``hip_mass=12.0``.
    """

    def __init__(
        self,
        kind: str = "compass",
        params: Optional[WalkerParams] = None,
        *,
        slope: float = 0.0,
        control_dt: float = 0.01,
        timestep: float = DEFAULT_TIMESTEP,
        ignore_scuffing: Optional[bool] = None,
        **param_kwargs: float,
    ) -> None:
        if params is None:
            params = make_params(kind, **param_kwargs)
        elif param_kwargs or params.kind != kind:
            raise ValueError(f"pass either {kind!r} params or keyword parameters, not both or another kind's")
        frame_skip = round(control_dt / timestep)
        if frame_skip < 1 or abs(frame_skip * timestep - control_dt) > 1e-9:
            raise ValueError(f"control_dt must be a positive multiple of timestep={timestep}, got {control_dt}")
        self.kind = kind
        self.params = params
        self.model = build_model(params, timestep)
        self.data = mujoco.MjData(self.model)
        self.frame_skip = frame_skip
        self.dt = frame_skip * timestep
        self.has_feet = kind != "compass"
        self.has_knees = kind in ("knee", "torso")
        self.has_torso = kind == "torso"
        self.ignore_scuffing = not self.has_knees if ignore_scuffing is None else bool(ignore_scuffing)
        self._trailing_foot_lifts_at_impact = not self.has_feet and self.ignore_scuffing
        self._index_model()
        self._renderer: Optional[mujoco.Renderer] = None
        self._contact_enabled = [True, True]
        self._ankle_servo = [False, False]
        self.set_slope(slope)
        self.set_rest_pose(0.0)

    def _index_model(self) -> None:
        m = self.model
        joint = m.joint
        self._rooty_q, self._rooty_v = int(joint("rooty").qposadr[0]), int(joint("rooty").dofadr[0])
        self._hip_q, self._hip_v = int(joint("hip").qposadr[0]), int(joint("hip").dofadr[0])
        self._hip_body = m.body("hip").id
        self._hip_act = m.actuator("hip").id
        if self.has_knees:
            self._thigh_length, self._shank_length = self.params.thigh_length, self.params.knee_height
            self._knee_q = [int(joint(f"knee_{s}").qposadr[0]) for s in _SIDES]
            self._knee_v = [int(joint(f"knee_{s}").dofadr[0]) for s in _SIDES]
            self._knee_act = [m.actuator(f"knee_{s}").id for s in _SIDES]
        if self.has_torso:
            self._torso_q, self._torso_v = int(joint("torso").qposadr[0]), int(joint("torso").dofadr[0])
            self._torso_act = m.actuator("torso").id
        if self.has_feet:
            self._ankle_q = [int(joint(f"ankle_{s}").qposadr[0]) for s in _SIDES]
            self._ankle_v = [int(joint(f"ankle_{s}").dofadr[0]) for s in _SIDES]
            self._ankle_act = [m.actuator(f"ankle_{s}").id for s in _SIDES]
            self._ankle_body = [m.body(f"foot_{s}").id for s in _SIDES]
            self._foot_geoms = [[m.geom(f"heel_{s}").id, m.geom(f"toe_{s}").id] for s in _SIDES]
            # critically damped levelling servo for the foot's inertia about its ankle
            w = SWING_FOOT_SERVO_FREQUENCY
            inertia = [m.body_mass[b] * float(np.sum(m.body_ipos[b] ** 2)) + m.body_inertia[b, 1]
                       for b in self._ankle_body]
            self._servo_gains = [(i * w * w, 2.0 * i * w) for i in inertia]
            self._ankle_height = 0.0  # the ankle is at sole level
            self._ankle_to_hip = self.params.leg_length
        else:
            self._leg_body = [m.body(f"leg_{s}").id for s in _SIDES]
            self._foot_geoms = [[m.geom(f"foot_{s}").id] for s in _SIDES]
            self._ankle_height = CONTACT_RADIUS  # the point foot's "ankle" is its sphere's centre
            self._ankle_to_hip = self.params.leg_length - CONTACT_RADIUS
        self._geom_side = [-1] * m.ngeom
        for side, geoms in enumerate(self._foot_geoms):
            for geom in geoms:
                self._geom_side[geom] = side
        self._foot_contype = int(m.geom_contype[self._foot_geoms[0][0]])
        self._foot_conaffinity = int(m.geom_conaffinity[self._foot_geoms[0][0]])
        self._act_q = [int(m.jnt_qposadr[m.actuator_trnid[i, 0]]) for i in range(m.nu)]
        self._act_gear = m.actuator_gear[:, 0].tolist()
        self._foot_body = self._ankle_body if self.has_feet else self._leg_body
        self._foot_root = [int(m.body_rootid[b]) for b in self._foot_body]
        # Views into MjData, fetched once (MjData never reallocates them): each attribute access through the
        # bindings costs about a microsecond.
        d = self.data
        self._qpos, self._qvel, self._ctrl, self._xfrc_applied = d.qpos, d.qvel, d.ctrl, d.xfrc_applied
        self._qfrc_bias, self._actuator_force = d.qfrc_bias, d.actuator_force
        self._xpos, self._geom_xpos, self._cvel, self._subtree_com = d.xpos, d.geom_xpos, d.cvel, d.subtree_com
        #: How far (s) the levelling servo's target leads the shank's pitch (see _write_controls).
        self._servo_lead = 2.0 / SWING_FOOT_SERVO_FREQUENCY + 0.5 * self.dt
        self._camera = m.camera("track").id

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_renderer"] = None  # an OpenGL context: a copy makes its own when it renders
        return state

    def __setstate__(self, state: dict) -> None:
        # A pickled or deep-copied view of MjData is an array of its own: fetch the views of the copy's data again.
        self.__dict__.update(state)
        self._index_model()

    def set_slope(self, slope: float) -> None:
        """Tilt gravity for a slope γ (rad): ``g (sin γ, 0, -cos γ)`` in the slope frame. The camera tilts with
        it, so images show true vertical up and the ground running downhill."""
        self.slope = float(slope)
        s, c = math.sin(self.slope), math.cos(self.slope)
        self.model.opt.gravity[:] = (GRAVITY * s, 0.0, -GRAVITY * c)
        image_right, image_up, backwards = (c, 0.0, s), (-s, 0.0, c), (0.0, -1.0, 0.0)
        self.model.cam_mat0[self._camera] = np.array([image_right, image_up, backwards]).T.ravel()

    # ----------------------------------------------------------------------------------------------- state
    def set_gait_state(self, theta_st: float, theta_sw: float, dtheta_st: float, dtheta_sw: float,
                       stance_leg: str = "a") -> None:
        """Put the walker in the gait state ``(θ_st, θ_sw, θ̇_st, θ̇_sw)`` (docs/conventions.md).

        ``stance_leg`` (``"a"`` or ``"b"``) stands, its foot on the ground at x = 0 and at rest; knees are
        straight, feet flat (parallel to the ground), the torso along the ground normal. Torques, pushes and the
        heel-strike record are cleared.
        """
        if stance_leg not in _SIDES:
            raise ValueError(f"stance_leg must be 'a' or 'b', got {stance_leg!r}")
        st = _SIDES.index(stance_leg)
        sw = 1 - st
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        r = self._ankle_to_hip
        d.qpos[0] = r * math.sin(theta_st)
        d.qpos[1] = self._ankle_height + r * math.cos(theta_st) - INITIAL_SINK
        d.qvel[0] = r * math.cos(theta_st) * dtheta_st
        d.qvel[1] = -r * math.sin(theta_st) * dtheta_st
        theta, dtheta = [0.0, 0.0], [0.0, 0.0]
        theta[st], theta[sw], dtheta[st], dtheta[sw] = theta_st, theta_sw, dtheta_st, dtheta_sw
        d.qpos[self._rooty_q], d.qvel[self._rooty_v] = theta[0], dtheta[0]
        d.qpos[self._hip_q], d.qvel[self._hip_v] = theta[1] - theta[0], dtheta[1] - dtheta[0]
        if self.has_feet:
            for side in range(2):
                d.qpos[self._ankle_q[side]], d.qvel[self._ankle_v[side]] = -theta[side], -dtheta[side]
        if self.has_torso:
            d.qpos[self._torso_q], d.qvel[self._torso_v] = -theta[0], -dtheta[0]
        self._stance = st
        self._torques = dict.fromkeys(_TORQUES, 0.0)
        self._push_force, self._push_steps_left = 0.0, 0
        for side in range(2):
            self._enable_contact(side, True)
            if self.has_feet:
                self._set_ankle_servo(side, False)
        self.heel_strike = False
        self.step_positive_work = 0.0
        mujoco.mj_forward(m, d)
        swing_foot_rising = d.qvel[1] + r * math.sin(theta_sw) * dtheta_sw > 0.0
        if self.ignore_scuffing and (
            self._lowest_foot_point(sw) < -SUPPORT_TOLERANCE
            or (self._trailing_foot_lifts_at_impact and swing_foot_rising and theta_sw > theta_st)
        ):
            self._enable_contact(sw, False)
            mujoco.mj_forward(m, d)
        self._previous_swing_height = self._lowest_foot_point(sw)
        self._update_contacts()
        if swing_foot_rising and theta_sw > theta_st and self.has_feet:
            # A post-impact state: the trailing foot is leaving the ground (the analytic heel strike's
            # assumption), so it starts under its levelling servo rather than under the trailing-ankle torque.
            self._contacts[sw] = _IN_THE_AIR
        self._was_on_ground = [c.in_contact for c in self._contacts]
        self._update_zmp()

    def set_rest_pose(self, half_angle: float, stance_leg: str = "a") -> None:
        """Stand still on both feet, the legs ``half_angle`` (rad) either side of the normal, ``stance_leg``
        leading."""
        self.set_gait_state(-half_angle, half_angle, 0.0, 0.0, stance_leg)

    def _leg_angles(self) -> tuple[list[float], list[float]]:
        """Angles and rates of legs a and b: the pitch of each foot-to-hip line."""
        q, v = self._qpos.tolist(), self._qvel.tolist()
        thigh = [q[self._rooty_q], q[self._rooty_q] + q[self._hip_q]]
        dthigh = [v[self._rooty_v], v[self._rooty_v] + v[self._hip_v]]
        if not self.has_knees:
            return thigh, dthigh
        lt, ls = self._thigh_length, self._shank_length
        angles, rates = [], []
        for side in range(2):
            phi_t, dphi_t = thigh[side], dthigh[side]
            phi_s, dphi_s = phi_t + q[self._knee_q[side]], dphi_t + v[self._knee_v[side]]
            # ankle-to-hip vector of the thigh-shank chain and its rate
            x = lt * math.sin(phi_t) + ls * math.sin(phi_s)
            z = lt * math.cos(phi_t) + ls * math.cos(phi_s)
            dx = lt * math.cos(phi_t) * dphi_t + ls * math.cos(phi_s) * dphi_s
            dz = -lt * math.sin(phi_t) * dphi_t - ls * math.sin(phi_s) * dphi_s
            angles.append(math.atan2(x, z))
            rates.append((dx * z - x * dz) / (x * x + z * z))
        return angles, rates

    def gait_state(self) -> np.ndarray:
        """``(θ_st, θ_sw, θ̇_st, θ̇_sw)``, the stance leg (on the ground, tracked across heel strikes) first."""
        return np.array(self.gait_state_list())

    def gait_state_list(self) -> list[float]:
        """:meth:`gait_state` as a list of floats."""
        angles, rates = self._leg_angles()
        st, sw = self._stance, 1 - self._stance
        return [angles[st], angles[sw], rates[st], rates[sw]]

    @property
    def stance_leg(self) -> str:
        """Which MuJoCo leg, ``"a"`` or ``"b"``, is the stance leg."""
        return _SIDES[self._stance]

    def hip_position(self) -> np.ndarray:
        """Hip ``(x, z)`` in the slope frame (m): along the ground and along its normal."""
        return self.data.qpos[:2].copy()

    def hip_velocity(self) -> np.ndarray:
        """Hip velocity ``(ẋ, ż)`` in the slope frame (m/s)."""
        return self.data.qvel[:2].copy()

    def ankle_x(self) -> tuple[float, float]:
        """Along-ground position (m) of the ankles (the compass twin: the point feet) of legs a and b."""
        if self.has_feet:
            xpos = self._xpos
            return float(xpos[self._ankle_body[0], 0]), float(xpos[self._ankle_body[1], 0])
        xpos = self._geom_xpos
        return float(xpos[self._foot_geoms[0][0], 0]), float(xpos[self._foot_geoms[1][0], 0])

    # --------------------------------------------------------------------------------------------- actions
    def apply_torques(
        self,
        hip: float = 0.0,
        stance_ankle: float = 0.0,
        trailing_ankle: float = 0.0,
        *,
        stance_knee: float = 0.0,
        swing_knee: float = 0.0,
        torso: float = 0.0,
    ) -> None:
        """Hold these torques (N m, project convention) through the following control steps."""
        if not self.has_knees and (stance_knee or swing_knee):
            raise ValueError(f"the {self.kind} walker has no knees: stance_knee and swing_knee must be 0")
        if not self.has_torso and torso:
            raise ValueError(f"the {self.kind} walker has no torso: torso must be 0")
        t = self._torques
        t["hip"], t["stance_ankle"], t["trailing_ankle"] = hip, stance_ankle, trailing_ankle
        t["stance_knee"], t["swing_knee"], t["torso"] = stance_knee, swing_knee, torso

    def apply_push(self, force_x: float, duration: float) -> None:
        """Push the hip along the ground with ``force_x`` (N) for ``duration`` (s), in whole control steps
        (at least one)."""
        self._push_force = float(force_x)
        self._push_steps_left = max(1, round(duration / self.dt))

    def _write_controls(self) -> None:
        t, ctrl, couples = self._torques, self._ctrl, self._xfrc_applied
        st, sw = self._stance, 1 - self._stance
        hip = t["hip"] if sw == 1 else -t["hip"]
        if self.has_torso:
            ctrl[self._torso_act] = t["torso"]
            if st == 1:
                hip -= t["torso"]
        ctrl[self._hip_act] = hip
        if self.has_knees:
            ctrl[self._knee_act[st]] = t["stance_knee"]
            ctrl[self._knee_act[sw]] = t["swing_knee"]
        ankle = (t["stance_ankle"], t["trailing_ankle"]) if st == 0 else (t["trailing_ankle"], t["stance_ankle"])
        q = None
        for side in range(2):
            on_ground = self._contacts[side].in_contact
            if not self.has_feet:
                couples[self._leg_body[side], 4] = ankle[side] if on_ground else 0.0
                continue
            self._set_ankle_servo(side, not on_ground)
            if on_ground:
                ctrl[self._ankle_act[side]] = ankle[side]
            else:
                # The hinge angle that levels the foot is minus the pitch of its shank, which turns at the shank's
                # rate: the target leads it by the servo's lag (kd/kp) and by half the control step it is held for.
                # The gravity (and Coriolis) moment on the foot about its ankle, qfrc_bias of the hinge, is fed
                # forward: the foot's centre of mass is off its ankle and would otherwise hang it toe-down.
                if q is None:
                    q, v = self._qpos.tolist(), self._qvel.tolist()
                shank = q[self._rooty_q] + (q[self._hip_q] if side == 1 else 0.0)
                shank_rate = v[self._rooty_v] + (v[self._hip_v] if side == 1 else 0.0)
                if self.has_knees:
                    shank += q[self._knee_q[side]]
                    shank_rate += v[self._knee_v[side]]
                bias = float(self._qfrc_bias[self._ankle_v[side]]) / self._servo_gains[side][0]
                ctrl[self._ankle_act[side]] = -(shank + self._servo_lead * shank_rate) + bias
        couples[self._hip_body, 0] = self._push_force if self._push_steps_left > 0 else 0.0
        self._push_steps_left = max(0, self._push_steps_left - 1)

    def _set_ankle_servo(self, side: int, servo: bool) -> None:
        if servo == self._ankle_servo[side]:
            return
        m, act = self.model, self._ankle_act[side]
        kp, kd = self._servo_gains[side]
        m.actuator_gainprm[act, 0] = kp if servo else -1.0
        m.actuator_biasprm[act, :3] = (0.0, -kp, -kd) if servo else (0.0, 0.0, 0.0)
        self._ankle_servo[side] = servo

    # ------------------------------------------------------------------------------------------------ step
    def step(self) -> None:
        """Advance one control period with the held torques; update contacts, stance leg, heel strike, ZMP."""
        self._write_controls()
        q_before = self._qpos.tolist()
        legs_before = None if self.has_feet else self._leg_angles()[0]
        self._advance()
        q_after, forces = self._qpos.tolist(), self._actuator_force.tolist()
        work = 0.0
        for force, gear, q in zip(forces, self._act_gear, self._act_q):
            work += max(0.0, force * gear * (q_after[q] - q_before[q]))
        if legs_before is not None:
            legs_after = self._leg_angles()[0]
            for side in range(2):
                couple = self._xfrc_applied[self._leg_body[side], 4]
                work += max(0.0, couple * (legs_after[side] - legs_before[side]))
        self.step_positive_work = float(work)
        self._update_contacts()
        self._update_stance()
        self._update_zmp()

    def _advance(self) -> None:
        m, d = self.model, self.data
        if not (self._trailing_foot_lifts_at_impact and self._touchdown_possible()):
            mujoco.mj_step(m, d, self.frame_skip)
            return
        swing_geoms = self._foot_geoms[1 - self._stance]
        for steps_done in range(1, self.frame_skip + 1):
            mujoco.mj_step(m, d)
            if np.isin(d.contact.geom, swing_geoms).any():
                self._enable_contact(self._stance, False)
                mujoco.mj_step(m, d, self.frame_skip - steps_done)
                return

    def _touchdown_possible(self) -> bool:
        """The swing foot is in the air ahead of the stance foot with its contacts on and, descending as fast as
        over the last control step, would land within two control steps."""
        st, sw = self._stance, 1 - self._stance
        height = self._lowest_foot_point(sw)
        descent = self._previous_swing_height - height
        self._previous_swing_height = height
        ankle_x = self.ankle_x()
        return (self._contact_enabled[sw] and not self._contacts[sw].in_contact and ankle_x[sw] > ankle_x[st]
                and height < 2.0 * max(descent, 0.0))

    def _update_stance(self) -> None:
        on_ground = [c.in_contact for c in self._contacts]
        ankle_x = self.ankle_x()
        st, sw = self._stance, 1 - self._stance
        self.heel_strike = (self._contact_enabled[sw] and on_ground[sw] and not self._was_on_ground[sw]
                            and ankle_x[sw] > ankle_x[st])
        if self.heel_strike or (on_ground[sw] and not on_ground[st]):
            self._stance, st, sw = sw, sw, st
        if self.ignore_scuffing:
            ahead = ankle_x[sw] > ankle_x[st]
            # A walker rolling back lands on the foot behind (the analytic model's back landing): no scuffing then.
            hip_x, hip_vx = float(self._qpos[0]), float(self._qvel[0])
            rolling_back = hip_vx < 0.0 and hip_x < ankle_x[st]
            if self._contact_enabled[sw] and not on_ground[sw] and not ahead and not rolling_back:
                self._enable_contact(sw, False)
            elif (not self._contact_enabled[sw] and (ahead or rolling_back)
                  and self._lowest_foot_point(sw) > 0.0):
                self._enable_contact(sw, True)
        self._was_on_ground = on_ground

    def _enable_contact(self, side: int, enabled: bool) -> None:
        geoms = self._foot_geoms[side]
        self.model.geom_contype[geoms] = self._foot_contype if enabled else 0
        self.model.geom_conaffinity[geoms] = self._foot_conaffinity if enabled else 0
        self._contact_enabled[side] = enabled

    def _lowest_foot_point(self, side: int) -> float:
        xpos = self._geom_xpos
        return min(float(xpos[g, 2]) for g in self._foot_geoms[side]) - CONTACT_RADIUS

    def swing_foot_collides(self) -> bool:
        """Whether the swing foot's contacts are on (always, unless ``ignore_scuffing`` switched them off)."""
        return self._contact_enabled[1 - self._stance]

    # ------------------------------------------------------------------------------------------- contacts
    def _update_contacts(self) -> None:
        """Sum each foot's contacts: one pass over plain lists of MuJoCo's contact arrays, no MuJoCo call per
        contact (the contacts are few, and per-element NumPy arithmetic would cost more than this loop).

        The cone is elliptic (``build_model``), so a contact's force in its frame (normal, two tangents) is
        ``efc_force`` at its ``efc_address``, what ``mj_contactForce`` returns, on geom2. A foot's material point
        at a contact moves at ``v + ω × (p − c)``, with ``(ω, v)`` the foot's row of ``cvel``, the spatial velocity
        about its tree's centre of mass ``c``; planar (ω along y), its tangential part is ``v_x + ω_y (p_z − c_z)``.
        """
        d = self.data
        ncon = d.ncon
        if not ncon:
            self._contacts = [_IN_THE_AIR, _IN_THE_AIR]
            return
        contact = d.contact
        geoms, positions = contact.geom.tolist(), contact.pos.tolist()
        frames, addresses = contact.frame.tolist(), contact.efc_address.tolist()
        efc_force = d.efc_force.tolist()
        geom_side = self._geom_side
        normal, tangential, moment, slip = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        low, high = [math.inf, math.inf], [-math.inf, -math.inf]
        velocity: list = [None, None]
        for i in range(ncon):
            g1, g2 = geoms[i]
            side, sign = geom_side[g2], 1.0
            if side < 0:
                side, sign = geom_side[g1], -1.0
                if side < 0:
                    continue
            address = addresses[i]
            if address < 0:  # excluded from the constraint: carries no force
                continue
            fn, ft1, ft2 = efc_force[address], efc_force[address + 1], efc_force[address + 2]
            frame = frames[i]
            fz = sign * (fn * frame[2] + ft1 * frame[5] + ft2 * frame[8])
            if fz <= 0.0:
                continue
            x, z = positions[i][0], positions[i][2]
            normal[side] += fz
            tangential[side] += sign * (fn * frame[0] + ft1 * frame[3] + ft2 * frame[6])
            moment[side] += fz * x
            if x < low[side]:
                low[side] = x
            if x > high[side]:
                high[side] = x
            if velocity[side] is None:
                body = self._foot_body[side]
                velocity[side] = (self._cvel[body].tolist(), float(self._subtree_com[self._foot_root[side], 2]))
            (_, omega_y, _, vx, _, _), centre_z = velocity[side]
            speed = abs(vx + omega_y * (z - centre_z))
            if speed > slip[side]:
                slip[side] = speed
        self._contacts = [
            FootContact(True, normal[s], tangential[s], moment[s] / normal[s], slip[s], (low[s], high[s]))
            if normal[s] > 0.0 else _IN_THE_AIR
            for s in range(2)
        ]

    def _update_zmp(self) -> None:
        """Centre of pressure of all foot contacts (docs/conventions.md), relative to the stance ankle.

        The compass twin's ground couples τ shift it by ``-τ/N``: the point where the contact force alone would
        carry the couple. With no foot loaded it is reported as 0 and outside the support, as the analytic
        walker does, so that observations stay finite.
        """
        a, b = self._contacts
        total = a.normal_force + b.normal_force
        if total <= 0.0:
            self._zmp, self._zmp_in_support = 0.0, False
            return
        loaded = (a, b) if a.in_contact and b.in_contact else ((a,) if a.in_contact else (b,))
        moment = sum(c.normal_force * c.cop_x for c in loaded)
        if not self.has_feet:
            couples = self._xfrc_applied
            moment -= float(couples[self._leg_body[0], 4] + couples[self._leg_body[1], 4])
        zmp_x = moment / total
        low, high = min(c.support[0] for c in loaded), max(c.support[1] for c in loaded)
        self._zmp = zmp_x - self.ankle_x()[self._stance]
        self._zmp_in_support = low - SUPPORT_TOLERANCE <= zmp_x <= high + SUPPORT_TOLERANCE

    def foot_contacts(self) -> tuple[FootContact, FootContact]:
        """Ground reaction on the stance foot and on the swing (trailing) foot."""
        return self._contacts[self._stance], self._contacts[1 - self._stance]

    @property
    def phase(self) -> str:
        """``"double"`` when both feet are on the ground, else ``"single"``."""
        return "double" if self._contacts[0].in_contact and self._contacts[1].in_contact else "single"

    def zmp(self) -> float:
        """Centre of pressure of all foot contacts relative to the stance ankle (m); 0 when no foot is loaded."""
        return self._zmp

    def zmp_in_support(self) -> bool:
        """The ZMP lies within the support polygon: the span of the contact points of the loaded feet."""
        return self._zmp_in_support

    # ------------------------------------------------------------------------------------------ rendering
    def render_rgb(self, width: int = 480, height: int = 480) -> np.ndarray:
        """An RGB image (height, width, 3) from the camera that follows the hip."""
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (width, height):
            self.close()
            self._renderer = mujoco.Renderer(self.model, height, width)
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        """Release the renderer's OpenGL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
