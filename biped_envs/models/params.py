"""Physical parameters of the analytic walkers, validated once and packed into a float array for the kernels."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

# Index of each parameter in the array the numba kernels take (`CompassGaitParams.as_array`).
HIP_MASS = 0
LEG_MASS = 1
LEG_LENGTH = 2
LEG_COM = 3  # a: distance of the leg's point mass from the foot
GRAVITY = 4
SLOPE = 5
FOOT_HEEL = 6  # distance from the heel to the ankle
FOOT_TOE = 7  # distance from the ankle to the toe
FRICTION = 8  # static friction coefficient μs
BAUMGARTE = 9  # 1/s: constraint stabilisation rate of the four-bar double support
SIN_SLOPE = 10  # sin γ and cos γ, so that the kernels need no trigonometry of the constant slope
COS_SLOPE = 11
DYNAMIC_FRICTION = 12  # μd, the Coulomb coefficient of a sliding foot
FOOT_CONTACT = 13  # RIGID or SLIDE_AND_ROLL (``FOOT_CONTACTS``)
N_PARAMS = 14

# Contact models of the feet (``CompassGaitParams.foot_contact``).
RIGID = 0.0  # a foot that would slide or tip ends the episode (fall "slip" or "zmp")
SLIDE_AND_ROLL = 1.0  # the stance foot slides (Coulomb stick-slip) and rolls on its heel or toe (walker module)
FOOT_CONTACTS = {"rigid": RIGID, "slide_and_roll": SLIDE_AND_ROLL}
# Table 6.1 of the thesis.
THESIS_STATIC_FRICTION = 0.8
THESIS_DYNAMIC_FRICTION = 0.76


def real_number(name: str, value) -> float:
    """``value`` as a float if it is a real number (int, float or a numpy scalar or 0-d array of either; not a
    bool, a string or a complex), else a ValueError naming the parameter."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    return float(value)


def _interval(low, high, low_open: bool, high_open: bool) -> str:
    return f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"


def check_range(name: str, value: float, low: float, high: float, *, low_open: bool = False,
                high_open: bool = False) -> float:
    """Return ``value`` as a float or raise a ValueError naming the parameter and its allowed range (real numbers
    only: ``real_number``)."""
    try:
        value = real_number(name, value)
    except ValueError:
        raise ValueError(f"{name} must be a real number in {_interval(low, high, low_open, high_open)}, "
                         f"got {value!r}") from None
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if not math.isfinite(value) or below or above:
        raise ValueError(f"{name} must lie in {_interval(low, high, low_open, high_open)}, got {value!r}")
    return value


def check_integer(name: str, value, low: int, high: int | None = None) -> int:
    """Return ``value`` as an int if it is a whole number (an int, or a float or numpy scalar with an integer
    value; not a bool) in ``[low, high]`` (``high`` None: no upper bound), else a ValueError naming the parameter
    and its range."""
    where = f"[{low}, {'inf' if high is None else high}]"
    try:
        number = real_number(name, value)
    except ValueError:
        number = math.nan
    if not math.isfinite(number) or number != int(number):
        raise ValueError(f"{name} must be an integer in {where}, got {value!r}")
    number = int(value) if isinstance(value, (int, np.integer)) else int(number)
    if number < low or (high is not None and number > high):
        raise ValueError(f"{name} must be an integer in {where}, got {value!r}")
    return number


def check_pair(name: str, value, low: float, high: float) -> tuple[float, float]:
    """A ``(low, high)`` pair of real numbers with ``low <= first <= second <= high``, else a ValueError naming the
    parameter."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list, np.ndarray)) or len(value) != 2:
        raise ValueError(f"{name} must be a pair (low, high) with {low} <= low <= high <= {high}, got {value!r}")
    first = check_range(f"{name}[0]", value[0], low, high)
    return first, check_range(f"{name}[1]", value[1], first, high)


def _read_only_again(self, state: dict) -> None:
    """``__setstate__`` of the parameter classes: an unpickled or deep-copied array is writable, and numba compiles
    every kernel anew for a writable array (minutes); the copy's array is made read-only as the original's."""
    self.__dict__.update(state)
    self._array.flags.writeable = False


@dataclass(frozen=True)
class CompassGaitParams:
    """The compass gait of thesis ch. 3.4 with massless flat feet (ch. 4–6).

    Point masses: ``hip_mass`` at the hip and ``leg_mass`` on each leg at ``leg_com`` (a) from the foot, so
    b = ``leg_length`` − a from the hip. Each foot is massless and flat, ``foot_length`` long, with the ankle at
    ground level ``ankle_from_heel`` from its heel (default: the middle of the foot). ``foot_length = 0`` gives
    point feet, which can carry no ankle torque.

    Friction: ``static_friction`` μs bounds a sticking contact's reaction (|F_x| <= μs F_y), ``dynamic_friction``
    μd <= μs is the Coulomb coefficient of a sliding one (thesis Table 6.1: 0.8 and 0.76; ``dynamic_friction``
    defaults to 0.95 μs, the thesis' ratio). ``friction`` sets both to one value (μs = μd) and may not be given with
    either; after construction ``friction`` holds μs. ``foot_contact``: ``"rigid"`` (a foot that would slide or tip
    ends the episode) or ``"slide_and_roll"`` (the stance foot slides and rolls: ``biped_envs.models.walker``).
    """

    hip_mass: float = 10.0
    leg_mass: float = 5.0
    leg_length: float = 1.0
    leg_com: float = 0.5
    gravity: float = 9.81
    slope: float = 0.0
    foot_length: float = 0.30
    ankle_from_heel: float | None = None
    friction: float | None = None
    static_friction: float | None = None
    dynamic_friction: float | None = None
    foot_contact: str = "rigid"
    baumgarte_rate: float = 20.0
    _array: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "hip_mass", check_range("hip_mass", self.hip_mass, 0.0, 1e4, low_open=True))
        set_(self, "leg_mass", check_range("leg_mass", self.leg_mass, 0.0, 1e4, low_open=True))
        set_(self, "leg_length", check_range("leg_length", self.leg_length, 0.0, 100.0, low_open=True))
        set_(self, "leg_com", check_range("leg_com", self.leg_com, 0.0, self.leg_length, low_open=True,
                                          high_open=True))
        set_(self, "gravity", check_range("gravity", self.gravity, 0.0, 1e3, low_open=True))
        set_(self, "slope", check_range("slope", self.slope, -math.pi / 4, math.pi / 4))
        set_(self, "foot_length", check_range("foot_length", self.foot_length, 0.0, self.leg_length))
        heel = self.foot_length / 2 if self.ankle_from_heel is None else self.ankle_from_heel
        set_(self, "ankle_from_heel", check_range("ankle_from_heel", heel, 0.0, self.foot_length))
        if self.friction is not None:
            if self.static_friction is not None or self.dynamic_friction is not None:
                raise ValueError("give friction (static = dynamic) or static_friction and dynamic_friction, "
                                 f"not both: got friction={self.friction!r}, "
                                 f"static_friction={self.static_friction!r}, "
                                 f"dynamic_friction={self.dynamic_friction!r}")
            mu_s = mu_d = check_range("friction", self.friction, 0.0, 10.0, low_open=True)
        else:
            mu_s = THESIS_STATIC_FRICTION if self.static_friction is None else self.static_friction
            mu_s = check_range("static_friction", mu_s, 0.0, 10.0, low_open=True)
            mu_d = self.dynamic_friction
            if mu_d is None:
                mu_d = THESIS_DYNAMIC_FRICTION if self.static_friction is None else (
                    THESIS_DYNAMIC_FRICTION / THESIS_STATIC_FRICTION * mu_s)
            mu_d = check_range("dynamic_friction", mu_d, 0.0, mu_s)
        set_(self, "friction", mu_s)
        set_(self, "static_friction", mu_s)
        set_(self, "dynamic_friction", mu_d)
        if not isinstance(self.foot_contact, str) or self.foot_contact not in FOOT_CONTACTS:
            raise ValueError(f"foot_contact must be one of {sorted(FOOT_CONTACTS)}, got {self.foot_contact!r}")
        set_(self, "baumgarte_rate", check_range("baumgarte_rate", self.baumgarte_rate, 0.0, 1e3))
        array = np.zeros(N_PARAMS)
        array[HIP_MASS] = self.hip_mass
        array[LEG_MASS] = self.leg_mass
        array[LEG_LENGTH] = self.leg_length
        array[LEG_COM] = self.leg_com
        array[GRAVITY] = self.gravity
        array[SLOPE] = self.slope
        array[FOOT_HEEL] = self.ankle_from_heel
        array[FOOT_TOE] = self.foot_length - self.ankle_from_heel
        array[FRICTION] = self.friction
        array[BAUMGARTE] = self.baumgarte_rate
        array[SIN_SLOPE] = math.sin(self.slope)
        array[COS_SLOPE] = math.cos(self.slope)
        array[DYNAMIC_FRICTION] = mu_d
        array[FOOT_CONTACT] = FOOT_CONTACTS[self.foot_contact]
        array.flags.writeable = False
        set_(self, "_array", array)

    @property
    def total_mass(self) -> float:
        return self.hip_mass + 2 * self.leg_mass

    @property
    def toe_length(self) -> float:
        """Distance from the ankle to the toe."""
        return self.foot_length - self.ankle_from_heel

    def as_array(self) -> np.ndarray:
        """The parameters as the read-only float array the kernels index with the constants of this module."""
        return self._array

    __setstate__ = _read_only_again


# Indices of the rimless wheel's parameter array.
RW_LEG_LENGTH = 0
RW_GRAVITY = 1
RW_SLOPE = 2
RW_SPOKES = 3


@dataclass(frozen=True)
class RimlessWheelParams:
    """Rimless wheel (thesis ch. 3.2): a point mass on ``spokes`` massless spokes of ``leg_length``."""

    spokes: int = 8
    leg_length: float = 1.0
    gravity: float = 9.81
    slope: float = 0.08
    _array: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "spokes", check_integer("spokes", self.spokes, 3, 1000))
        set_(self, "leg_length", check_range("leg_length", self.leg_length, 0.0, 100.0, low_open=True))
        set_(self, "gravity", check_range("gravity", self.gravity, 0.0, 1e3, low_open=True))
        set_(self, "slope", check_range("slope", self.slope, -math.pi / 4, math.pi / 4))
        array = np.array([self.leg_length, self.gravity, self.slope, float(self.spokes)])
        array.flags.writeable = False
        set_(self, "_array", array)

    __setstate__ = _read_only_again

    @property
    def half_spoke_angle(self) -> float:
        """π/n: the stance spoke's angle from the normal at each impact."""
        return math.pi / self.spokes

    def as_array(self) -> np.ndarray:
        return self._array


@dataclass(frozen=True)
class SimplestWalkerParams:
    """Garcia et al.'s simplest walking model (1998): the compass gait in the limit m/mH → 0 with the leg mass at
    the foot, in units where leg length = g = 1 (time in units of sqrt(L/g))."""

    slope: float = 0.009
    _array: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "slope", check_range("slope", self.slope, -math.pi / 4, math.pi / 4))
        array = np.array([self.slope])
        array.flags.writeable = False
        object.__setattr__(self, "_array", array)

    __setstate__ = _read_only_again

    def as_array(self) -> np.ndarray:
        return self._array
