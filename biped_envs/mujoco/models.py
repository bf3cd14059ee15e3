"""Parameters of the MuJoCo walkers and the compiled ``mujoco.MjModel`` built from them.

Each walker kind has one frozen dataclass of physical parameters (SI units) that checks itself on construction,
and an MJCF file in ``biped_envs/assets`` that fixes the topology (bodies, joints, actuators, contact classes).
:func:`build_model` loads the file into a ``mujoco.MjSpec``, writes every mass, length and the friction from the
parameters into it, sets the integrator and contact stiffness, and compiles.

| kind | file | parameters |
| --- | --- | --- |
| ``"compass"`` | compass.xml | :class:`CompassParams`: point masses, point feet (twin of the analytic compass gait) |
| ``"footed"`` | footed.xml | :class:`FootedParams`: the compass twin with flat, light feet on ankle hinges |
| ``"knee"`` | knee.xml | :class:`KneeParams`: thesis Table 6.1, hip, one-way knee and ankle on each leg |
| ``"torso"`` | torso.xml | :class:`TorsoParams`: the knee walker with a torso link and a mass at its end |

Point masses are bodies with the given mass and a tiny rotational inertia (:data:`POINT_INERTIA`), so the
mass matrix is that of the analytic point-mass model. Feet are not points: each has its mass spread over its
sole (:func:`sole_inertia`). As a point mass a foot with a mid-foot ankle had 1e-6 kg m² about it, and the
stance foot chattered under ankle torque: the footed walker's stance foot under ±10 N m alternating every 30 ms
peaked at 3.6 kN normal force; with the sole's inertia it peaks at 234 N.

Contact and integration (the choices that make MuJoCo's soft contact behave like the analytic rigid, plastic
heel strike; ``scripts/crossval_passive_compass.py`` measures the result):

- ``timestep`` 0.002 s (five physics steps per 0.01 s control step) with the ``implicitfast`` integrator, which
  also integrates the swing-foot servo's damping implicitly. RK4 (Gymnasium's Walker2d) tracks the analytic
  passive gait a little closer (step period +0.4 % against +1.7 %) but costs four times as much per step, which
  would put the envs below Walker2d-v5's step rate.
- Contact ``solref = (2·timestep, 1)``: the shortest time constant MuJoCo integrates stably (it clamps shorter
  ones), critically damped so a heel strike does not bounce: the impact is plastic and lasts a few milliseconds.
- Contact ``solimp = (0.9, 0.999, 0.001)``: impedance 0.9 at the surface, rising to 0.999 within 1 mm of
  penetration. The low end is what keeps a lightly loaded foot on the ground. MuJoCo drives a contact's
  acceleration ``J q̈`` to its reference and omits ``J̇ q̇``; for a foot at rest at the end of a leg turning at
  ω that term is the centripetal ``ω² L`` along the leg, so the foot settles where ``k r = ω² L − R N``
  (``k`` the reference stiffness, ``R = (1 − d)/d · A`` the regularisation at impedance ``d``, ``N`` the
  normal force): it floats off the ground once ``ω² L > R N``. At ``d = 0.99`` the front foot of a four-bar
  push-off, which carries 5–10 N, left the ground half-way through the phase; ``d = 0.9`` makes ``R`` eleven
  times larger and holds it until 8 ms before the analytic front foot slips (``scripts/crossval_four_bar.py``).
  The price is a softer first response to a torque step: in the first 2 ms physics step the contact takes up
  1.5 % of an ankle torque's effect on the stance leg, a transient that is 0.3 % over a 10 ms control step,
  and a compass twin standing on both feet sinks 22 µm (1.3 µm at 0.99). Heel strikes penetrate deeper than
  1 mm, where the impedance is 0.999.
- Joint limits (knee stop, ankle range) keep the nearly hard ``(0.99, 0.999, 0.001)``
  (:data:`JOINT_LIMIT_SOLIMP`): no lightly loaded limit has to hold a turning link.
- Friction: MuJoCo has one Coulomb coefficient per contact, used both for sticking and for sliding; it cannot
  hold the thesis' two (static μs = 0.8, dynamic μd = 0.76, Table 6.1). The parameter ``friction`` is μs,
  because what the walkers need right is the onset of slip (``info["slip"]`` is ``|F_x| > μ F_y``, the thesis'
  ch. 5 rule); a foot that has started to slide is a fall for every task, so the 5 % lower sliding friction
  never shapes a gait. The cone is elliptic, which in a plane is exactly Coulomb's ``|F_x| <= μ F_y``, with
  ``impratio = 10``: MuJoCo's friction is a soft constraint that lets a loaded foot creep, and a high impratio
  makes the frictional part stiffer than the normal one: a standing foot creeps at a few micrometres per second.
  Torsional and rolling friction are negligible (0.005, 0.0001).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Union

import mujoco

from biped_envs.models.params import check_range

ASSETS_DIR = Path(__file__).resolve().parent.parent / "assets"

#: Rotational inertia (kg m^2) of a point-mass body: small against m·r^2 of any mass here, large enough for
#: MuJoCo's inertia checks.
POINT_INERTIA = 1e-6
#: Radius (m) of the contact spheres: the compass twin's point feet and the heel and toe of a flat foot.
#: A sphere rolls, so the compass twin's foot point advances r·Δθ per step (2.7 mm, 0.5 % of a step length).
CONTACT_RADIUS = 0.005
#: Width (m) of a sole (the feet's box geoms are this wide); it sets the feet's roll and yaw inertia only.
SOLE_WIDTH = 0.06
#: Knee flexion range (rad): 0 is the one-way stop (straight leg), 2.6 rad is the folded knee of Walker2d.
KNEE_FLEXION_RANGE = (0.0, 2.6)
#: Ankle range (rad) of the foot relative to its leg.
ANKLE_RANGE = (-1.2, 1.2)
#: Contact impedance (dmin, dmax, width): soft at the surface, hard at depth, see the module docstring.
CONTACT_SOLIMP = (0.9, 0.999, 0.001)
#: Impedance (dmin, dmax, width) of the joint limits: nearly hard.
JOINT_LIMIT_SOLIMP = (0.99, 0.999, 0.001)
#: Default physics timestep (s) of the models.
DEFAULT_TIMESTEP = 0.002
#: Torsional and rolling friction coefficients of the foot contacts (negligible).
SPIN_ROLL_FRICTION = (0.005, 0.0001)
#: Upper bounds of the parameters, those of the analytic walkers (biped_envs.models.params).
MAX_MASS = 1e4  # kg
MAX_LENGTH = 100.0  # m
MAX_FRICTION = 10.0


def _check_mass(name: str, value: float) -> None:
    check_range(name, value, 0.0, MAX_MASS, low_open=True)


def _check_foot(foot_length: float, ankle_from_heel: float, leg_length: float) -> None:
    check_range("foot_length", foot_length, 0.0, leg_length, low_open=True, high_open=True)
    check_range("ankle_from_heel", ankle_from_heel, 0.0, foot_length)


@dataclass(frozen=True)
class CompassParams:
    """Compass-gait twin: the analytic model's parameters (thesis §3.4, Goswami et al. 1996).

    Attributes:
        hip_mass: point mass ``mH`` at the hip (kg).
        leg_mass: point mass ``m`` on each leg (kg).
        leg_length: foot-to-hip length ``L`` (m).
        leg_com: distance ``a`` of the leg mass from the foot (m); ``b = L - a`` from the hip.
        friction: Coulomb coefficient of foot-ground contact (thesis Table 6.1: μs = 0.8).
    """

    kind: ClassVar[str] = "compass"

    hip_mass: float = 10.0
    leg_mass: float = 5.0
    leg_length: float = 1.0
    leg_com: float = 0.5
    friction: float = 0.8

    def __post_init__(self) -> None:
        _check_mass("hip_mass", self.hip_mass)
        _check_mass("leg_mass", self.leg_mass)
        check_range("leg_length", self.leg_length, 0.0, MAX_LENGTH, low_open=True)
        check_range("leg_com", self.leg_com, 0.0, self.leg_length, low_open=True, high_open=True)
        check_range("friction", self.friction, 0.0, MAX_FRICTION, low_open=True)

    @property
    def leg_mass_from_hip(self) -> float:
        """Distance ``b = L - a`` of the leg mass from the hip (m)."""
        return self.leg_length - self.leg_com

    @property
    def total_mass(self) -> float:
        return self.hip_mass + 2 * self.leg_mass


@dataclass(frozen=True)
class FootedParams(CompassParams):
    """Footed walker (thesis ch. 6 four-bar walker): the compass twin plus a flat foot on each ankle.

    The feet are light (0.05 kg, spread over the sole) to match the analytic model's massless feet, and shaped as
    its feet are (``CompassGaitParams``: 0.30 m with the ankle mid-sole), so that every task runs on the same walker
    in both simulations. (Table 6.1's foot, ankle 0.10 m from the heel, is the knee walkers'; with its 0.20 m toe no
    push-off from rest starts a stance whose half-width lies between heel and toe: docs/rules_report.md.)

    Attributes (besides those of :class:`CompassParams`):
        foot_mass: mass of each foot, spread over the sole (kg).
        foot_length: heel-to-toe length of the sole (m); must be shorter than the leg.
        ankle_from_heel: distance of the ankle from the heel along the sole (m).
    """

    kind: ClassVar[str] = "footed"

    foot_mass: float = 0.05
    foot_length: float = 0.30
    ankle_from_heel: float = 0.15

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_mass("foot_mass", self.foot_mass)
        _check_foot(self.foot_length, self.ankle_from_heel, self.leg_length)

    @property
    def total_mass(self) -> float:
        return super().total_mass + 2 * self.foot_mass


@dataclass(frozen=True)
class KneeParams:
    """Knee walker, the thesis' final model (Table 6.1).

    Table 6.1 gives leg mass 0.5 kg, foot mass 2 kg, leg length 1 m, foot length "3 CM" (0.30 m: the
    ankle sits 10 cm from the heel of it), knee 50 cm above the ankle, μs 0.8 / μd 0.76. It gives no hip
    mass; 10 kg is the compass gait's (thesis §3.5). The leg mass is split equally between thigh and shank,
    each a point mass at the middle of its link, so a straight leg has its centre of mass half-way up, as
    the compass gait's (a = b = 0.5 m).

    Attributes:
        hip_mass: point mass at the hip (kg).
        thigh_mass: point mass at the middle of each thigh (kg).
        shank_mass: point mass at the middle of each shank (kg).
        foot_mass: mass of each foot, spread over the sole (kg).
        leg_length: ankle-to-hip length of a straight leg (m).
        knee_height: distance of the knee above the ankle (m).
        foot_length: heel-to-toe length of the sole (m).
        ankle_from_heel: distance of the ankle from the heel along the sole (m).
        friction: Coulomb coefficient of foot-ground contact.
    """

    kind: ClassVar[str] = "knee"

    hip_mass: float = 10.0
    thigh_mass: float = 0.25
    shank_mass: float = 0.25
    foot_mass: float = 2.0
    leg_length: float = 1.0
    knee_height: float = 0.5
    foot_length: float = 0.30
    ankle_from_heel: float = 0.10
    friction: float = 0.8

    def __post_init__(self) -> None:
        for name in ("hip_mass", "thigh_mass", "shank_mass", "foot_mass"):
            _check_mass(name, getattr(self, name))
        check_range("leg_length", self.leg_length, 0.0, MAX_LENGTH, low_open=True)
        check_range("knee_height", self.knee_height, 0.0, self.leg_length, low_open=True, high_open=True)
        _check_foot(self.foot_length, self.ankle_from_heel, self.leg_length)
        check_range("friction", self.friction, 0.0, MAX_FRICTION, low_open=True)

    @property
    def thigh_length(self) -> float:
        return self.leg_length - self.knee_height

    @property
    def total_mass(self) -> float:
        return self.hip_mass + 2 * (self.thigh_mass + self.shank_mass + self.foot_mass)


@dataclass(frozen=True)
class TorsoParams(KneeParams):
    """Walker with torso (thesis Fig. 6.1 C): the knee walker plus a torso link hinged at the hip.

    The thesis gives no torso numbers. The defaults put half the hip mass (5 kg) half a leg length (0.5 m)
    above the hip: heavy enough to matter for balance, the whole walker's centre of mass still near the hip.

    Attributes (besides those of :class:`KneeParams`):
        torso_mass: point mass at the far end of the torso link (kg).
        torso_length: hip-to-mass length of the torso link (m).
    """

    kind: ClassVar[str] = "torso"

    torso_mass: float = 5.0
    torso_length: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_mass("torso_mass", self.torso_mass)
        check_range("torso_length", self.torso_length, 0.0, MAX_LENGTH, low_open=True)

    @property
    def total_mass(self) -> float:
        return super().total_mass + self.torso_mass


WalkerParams = Union[CompassParams, FootedParams, KneeParams, TorsoParams]

PARAMS_BY_KIND: dict[str, type] = {cls.kind: cls for cls in (CompassParams, FootedParams, KneeParams, TorsoParams)}


def make_params(kind: str, **kwargs: float) -> WalkerParams:
    """The parameter dataclass of ``kind`` with ``kwargs`` overriding its defaults."""
    try:
        cls = PARAMS_BY_KIND[kind]
    except KeyError:
        raise ValueError(f"kind must be one of {sorted(PARAMS_BY_KIND)}, got {kind!r}") from None
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise TypeError(f"{cls.__name__} has no parameter(s) {unknown}; it has {sorted(known)}")
    return cls(**kwargs)


def _set_point_mass(body: mujoco.MjsBody, mass: float, position: tuple[float, float, float]) -> None:
    body.mass = mass
    body.ipos = position
    body.inertia = (POINT_INERTIA,) * 3


def _set_segment(spec: mujoco.MjSpec, geom: str, length: float, *, upwards: bool = False) -> None:
    spec.geom(geom).fromto = (0.0, 0.0, 0.0, 0.0, 0.0, length if upwards else -length)


def sole_inertia(mass: float, foot_length: float) -> tuple[float, float, float]:
    """Principal inertia (kg m^2) of a foot as a uniform box, the sole (``foot_length`` by :data:`SOLE_WIDTH` by
    ``2 CONTACT_RADIUS``), about its centre: roll (x), pitch (y, the one a planar walker uses, ``≈ m l^2 / 12``)
    and yaw (z)."""
    length2, width2, height2 = foot_length ** 2, SOLE_WIDTH ** 2, (2.0 * CONTACT_RADIUS) ** 2
    return mass * (width2 + height2) / 12.0, mass * (length2 + height2) / 12.0, mass * (length2 + width2) / 12.0


def _set_flat_foot(spec: mujoco.MjSpec, side: str, mass: float, foot_length: float, ankle_from_heel: float) -> None:
    """A sole with the ankle at its height, touching the ground through heel and toe spheres level with it; its
    mass is spread over the sole (:func:`sole_inertia`), centred mid-sole."""
    heel_x, toe_x = -ankle_from_heel, foot_length - ankle_from_heel
    foot = spec.body(f"foot_{side}")
    foot.mass = mass
    foot.ipos = (0.5 * (heel_x + toe_x), 0.0, 0.0)
    foot.inertia = sole_inertia(mass, foot_length)
    spec.geom(f"heel_{side}").pos = (heel_x, 0.0, CONTACT_RADIUS)
    spec.geom(f"toe_{side}").pos = (toe_x, 0.0, CONTACT_RADIUS)
    sole = spec.geom(f"sole_{side}")
    sole.pos = (0.5 * (heel_x + toe_x), 0.0, CONTACT_RADIUS)
    sole.size = (0.5 * foot_length, 0.5 * SOLE_WIDTH, CONTACT_RADIUS)


def _apply_compass(spec: mujoco.MjSpec, p: CompassParams) -> None:
    _set_point_mass(spec.body("hip"), p.hip_mass, (0.0, 0.0, 0.0))
    foot_centre = p.leg_length - CONTACT_RADIUS  # the sphere's lowest point is the foot point, L below the hip
    for side in "ab":
        _set_point_mass(spec.body(f"leg_{side}"), p.leg_mass, (0.0, 0.0, -p.leg_mass_from_hip))
        _set_segment(spec, f"leg_{side}", foot_centre)
        foot = spec.geom(f"foot_{side}")
        foot.pos = (0.0, 0.0, -foot_centre)
        foot.size = (CONTACT_RADIUS, 0.0, 0.0)


def _apply_footed(spec: mujoco.MjSpec, p: FootedParams) -> None:
    _set_point_mass(spec.body("hip"), p.hip_mass, (0.0, 0.0, 0.0))
    for side in "ab":
        _set_point_mass(spec.body(f"leg_{side}"), p.leg_mass, (0.0, 0.0, -p.leg_mass_from_hip))
        _set_segment(spec, f"leg_{side}", p.leg_length)
        spec.body(f"foot_{side}").pos = (0.0, 0.0, -p.leg_length)
        _set_flat_foot(spec, side, p.foot_mass, p.foot_length, p.ankle_from_heel)


def _apply_knee(spec: mujoco.MjSpec, p: KneeParams) -> None:
    _set_point_mass(spec.body("hip"), p.hip_mass, (0.0, 0.0, 0.0))
    for side in "ab":
        _set_point_mass(spec.body(f"thigh_{side}"), p.thigh_mass, (0.0, 0.0, -0.5 * p.thigh_length))
        _set_segment(spec, f"thigh_{side}", p.thigh_length)
        spec.body(f"shank_{side}").pos = (0.0, 0.0, -p.thigh_length)
        _set_point_mass(spec.body(f"shank_{side}"), p.shank_mass, (0.0, 0.0, -0.5 * p.knee_height))
        _set_segment(spec, f"shank_{side}", p.knee_height)
        spec.body(f"foot_{side}").pos = (0.0, 0.0, -p.knee_height)
        _set_flat_foot(spec, side, p.foot_mass, p.foot_length, p.ankle_from_heel)


def _apply_torso(spec: mujoco.MjSpec, p: TorsoParams) -> None:
    _apply_knee(spec, p)
    _set_point_mass(spec.body("torso"), p.torso_mass, (0.0, 0.0, p.torso_length))
    _set_segment(spec, "torso", p.torso_length, upwards=True)
    spec.geom("torso_mass").pos = (0.0, 0.0, p.torso_length)


_APPLY_BY_KIND = {"compass": _apply_compass, "footed": _apply_footed, "knee": _apply_knee, "torso": _apply_torso}


def build_model(params: WalkerParams, timestep: float = DEFAULT_TIMESTEP) -> mujoco.MjModel:
    """Compile the MuJoCo model of ``params`` (its kind's MJCF with every mass, length and the friction applied).

    The model is on level ground; :meth:`MujocoWalker.set_slope` tilts gravity for a slope.
    """
    check_range("timestep", timestep, 0.0, 0.01, low_open=True)
    spec = mujoco.MjSpec.from_file(str(ASSETS_DIR / f"{params.kind}.xml"))
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC  # MujocoWalker reads contact forces off efc_force
    contact_solref = (2.0 * timestep, 1.0)
    # The hip starts a leg length above the floor; rootz's ref makes its qpos the hip height.
    spec.body("hip").pos = (0.0, 0.0, params.leg_length)
    spec.joint("rootz").ref = params.leg_length
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:  # the floor, the feet, and the hip (and torso) a fall lands on
            geom.friction = (params.friction, *SPIN_ROLL_FRICTION)
            geom.solref = contact_solref
            geom.solimp[:3] = CONTACT_SOLIMP
    # The knee's one-way stop and the ankle's range are joint limits, as hard as the ground.
    for joint in spec.joints:
        limit_range = {"knee": KNEE_FLEXION_RANGE, "ankle": ANKLE_RANGE}.get(joint.classname.name)
        if limit_range is not None:
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            joint.range = limit_range
            joint.solref_limit = contact_solref
            joint.solimp_limit[:3] = JOINT_LIMIT_SOLIMP
    _APPLY_BY_KIND[params.kind](spec, params)
    return spec.compile()

