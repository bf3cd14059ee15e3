"""The MuJoCo walkers (compass twin, footed, knee, torso) as Gymnasium environments, for any task of ``biped_envs.tasks``.

One class, ``MujocoWalkerEnv``, in the style of Gymnasium's ``walker2d_v5.py``: a ``MujocoEnv`` whose model and data
are the ones ``biped_envs.mujoco.MujocoWalker`` builds from the validated physical parameters. The walker adapter
reads the MuJoCo state in the project's conventions (docs/conventions.md); this module adds the spaces, the task
(start, pushes, full stops, reward, success), the falls and the ``info`` contract shared with the analytic envs.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.envs.mujoco import MujocoEnv

from biped_envs.envs.arguments import (check_image_size, check_task_instance_kwargs, check_task_kwargs, checked_action,
                                       rate_limit)
from biped_envs.models.params import CompassGaitParams, check_range
from biped_envs.models.systems import TOE_SLIP_MIN_LOAD
from biped_envs.mujoco import MujocoWalker, make_params
from biped_envs.mujoco.models import ASSETS_DIR, DEFAULT_TIMESTEP, PARAMS_BY_KIND
from biped_envs.mujoco.walker import GRAVITY
from biped_envs.tasks import EpisodeSummary, Start, StepOutcome, Task, make_task, validated_gait_state

WALKERS = ("compass", "footed", "knee", "torso")
#: Tasks that need feet: standing still on two flat feet and pushing off is impossible on point feet.
TASKS_NEEDING_FEET = ("Start",)
#: Physical parameters of each walker (the fields of its ``biped_envs.mujoco`` dataclass); the compass twin also
#: takes the virtual foot (``foot_length``, ``ankle_from_heel``) that bounds its ground couples.
PHYSICAL_PARAMETERS = {kind: tuple(f.name for f in dataclasses.fields(PARAMS_BY_KIND[kind])) for kind in WALKERS}
COMPASS_VIRTUAL_FOOT = ("foot_length", "ankle_from_heel")
#: Every physical keyword of the class: a walker takes those of its kind (and the compass its virtual foot) only.
PHYSICAL_KWARGS = frozenset(COMPASS_VIRTUAL_FOOT).union(*PHYSICAL_PARAMETERS.values())

# Observation layout beyond CompassGaitEnv's first 8 entries.
OBS_STANCE_KNEE, OBS_SWING_KNEE, OBS_DSTANCE_KNEE, OBS_DSWING_KNEE = 8, 9, 10, 11
OBS_TORSO, OBS_DTORSO = 12, 13
N_OBS = {"compass": 8, "footed": 8, "knee": 12, "torso": 14}
N_ACTION = {"compass": 3, "footed": 3, "knee": 5, "torso": 6}

#: A stance foot whose contact points move along the ground faster than this (m/s) while its friction force is at
#: the Coulomb limit is slipping (``info["slip"]``). A sticking MuJoCo foot creeps at well under 1 mm/s (soft
#: friction); a foot is judged only from the control step after it landed, and only while it carries
#: TOE_SLIP_MIN_LOAD of the weight, as the analytic toe.
SLIP_SPEED = 0.05
#: ... and "at the Coulomb limit" means |F_x| >= this fraction of μ F_y. MuJoCo's contacts are soft: a landing foot
#: that the friction cone holds still comes to rest over a few milliseconds, sliding at 0.05–0.8 m/s meanwhile
#: with |F_x| / μ F_y ≈ 0.2–0.3; a foot that really slides sits on its cone (the ratio is 1.000 to three digits;
#: ``python -m rule_baselines.study friction``). Only the latter is Coulomb slip (thesis eq. 7.1), and only it is
#: a fall.
SLIP_FRICTION_FRACTION = 0.95
#: A stance foot pitched more than this (rad) off the ground has rotated about its toe or heel: the centre of
#: pressure reached the foot's edge, which the analytic walker counts as a ``"zmp"`` fall at once.
FOOT_ROTATION_LIMIT = 0.1
#: A centre of pressure outside the support polygon for longer than this (s) is a ``"zmp"`` fall (the compass
#: twin's ground couples can put it outside its virtual foot; MuJoCo's contact forces fluctuate for a few
#: milliseconds at impacts, hence not at once).
ZMP_GRACE_TIME = 0.02
#: For this long (s) after a heel strike the trailing foot is not judged for slip: the analytic impact lifts it at
#: once, MuJoCo's lasts a few milliseconds, through which the foot scrapes the ground as it unloads.
IMPACT_GRACE_TIME = 0.02
#: The hip (or the torso's mass) this close (m) to the ground, beyond its own radius, is a ``"hip_ground"`` fall.
HIP_GROUND_CLEARANCE = 1e-3
#: Standing at rest (for the tasks' "still walking"): both feet flat on the ground, the hip slower than this (m/s).
AT_REST_SPEED = 0.01
_FLOAT_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


class MujocoWalkerEnv(MujocoEnv):
    """
    ## Description
    The walkers of *A Rule Based Biped Dynamic Walking* simulated by MuJoCo (``biped_envs.mujoco``), planar like
    Gymnasium's Walker2d, on the same tasks as the analytic ``CompassGaitEnv`` (``biped_envs.tasks``: ``Passive``,
    ``Walk``, ``Start``, ``Recover``), with the same observation and action layout in their first entries and the
    same ``info`` contract (docs/conventions.md), so that the rule baselines and learned policies run on both.

    | ``walker`` | model (``biped_envs.mujoco``) | degrees of freedom |
    |------------|-------------------------------|--------------------|
    | ``"compass"`` | twin of the analytic compass gait: point masses, point feet; its ankle torques are ground couples | 4 |
    | ``"footed"`` | the compass twin with flat, light feet on ankle hinges (the four-bar walker of ch. 6) | 6 |
    | ``"knee"`` | thesis Table 6.1: hip, one-way knee and ankle on each leg, 2 kg feet | 8 |
    | ``"torso"`` | the knee walker with a torso link and a mass at its end (Fig. 6.1 C) | 9 |

    MuJoCo's contacts are soft: a heel strike lasts a few milliseconds instead of being an instantaneous plastic
    impact, a foot can slide while loaded, and a lightly loaded foot can briefly leave the ground; the falls below
    are defined so that these do not end an episode the analytic walker would continue.

    ## Action Space
    ``Box(-1, 1, (n,), float32)``, torques normalised by their limits (saturating at ±1), in the project's
    convention: each torque acts on a leg (or shank, torso), positive in the sense in which its angle grows.

    | Num | Action | Limit (N·m) | walkers |
    |-----|--------|-------------|---------|
    | 0 | hip torque on the swing (trailing) leg, reaction on the stance leg | ``max_hip_torque`` | all |
    | 1 | stance (leading) ankle torque on the stance leg | ``max_ankle_torque`` | all |
    | 2 | trailing ankle torque on the trailing leg (acts only in double support) | ``max_ankle_torque`` | all |
    | 3 | stance knee torque on the stance shank from its thigh (flexing > 0) | ``max_knee_torque`` | knee, torso |
    | 4 | swing knee torque on the swing shank from its thigh | ``max_knee_torque`` | knee, torso |
    | 5 | torso torque on the torso from the stance thigh (pitching it forward > 0) | ``max_torso_torque`` | torso |

    The compass twin has point feet: its ankle torques are couples from the ground on the legs, the torque a
    massless flat foot of ``foot_length`` (a virtual foot, in contact only through its point) would carry.

    ## Observation Space
    ``Box(-inf, inf, (n,), float64)``, n = 8 (compass, footed), 12 (knee), 14 (torso):

    | Num | Observation | Unit | walkers |
    |-----|-------------|------|---------|
    | 0 | θ_st, stance (leading) leg angle from the ground normal (ankle-to-hip line) | rad | all |
    | 1 | θ_sw, swing (trailing) leg angle | rad | all |
    | 2 | θ̇_st | rad/s | all |
    | 3 | θ̇_sw | rad/s | all |
    | 4 | β, rear foot pitch (heel raised > 0; double support only, else 0; always 0 on point feet) | rad | all |
    | 5 | β̇ | rad/s | all |
    | 6 | 1 in double support (both feet on the ground), else 0 | – | all |
    | 7 | 1 while the rear heel is raised (the rear foot touches only at its toe), else 0 | – | all |
    | 8 | stance knee flexion (0 straight) | rad | knee, torso |
    | 9 | swing knee flexion | rad | knee, torso |
    | 10 | stance knee flexion rate | rad/s | knee, torso |
    | 11 | swing knee flexion rate | rad/s | knee, torso |
    | 12 | torso pitch from the ground normal (forward > 0) | rad | torso |
    | 13 | torso pitch rate | rad/s | torso |

    ## Rewards
    The task's terms (``biped_envs.tasks``), each in ``info`` as ``reward_<term>``: ``forward`` (Passive) or
    ``speed`` (level ground), ``alive``, ``energy`` (positive actuator work, made dimensionless with the walker's
    total mass) and ``ctrl`` (on all the walker's actions). From v1 there is no alive bonus: standing still earns 0,
    and the return grows with the distance walked (up to the target speed).

    ## Starting State
    The task's start: a post-impact single-support state with uniform noise of ``reset_noise_scale`` (both feet
    flat on the ground, knees straight, the torso upright), or (Start) standing still on both feet with a random
    stance width. ``init_state`` (kwarg or ``reset(options=...)``) starts exactly at that gait state
    ``(θ_st, θ_sw, θ̇_st, θ̇_sw)``; with both rates zero and θ_sw = −θ_st the walker stands at rest on both feet.
    A full stop (Recover) puts the walker at rest on both feet at the stance width of the heel strike.

    ## Episode End
    Terminated when the walker falls (``info["fall_reason"]``):
    - ``"hip_ground"``: the hip (or the torso's mass) reaches the ground;
    - ``"slip"``: a loaded stance foot (judged from the control step after it landed, while it carries at least 5 %
      of the weight) slides faster than ``SLIP_SPEED`` = 0.05 m/s with its friction force at the Coulomb limit
      (``|F_x| >= 0.95 μ F_y``: a soft MuJoCo contact that holds a landing foot still takes a few milliseconds to
      stop it); ``info["slip"]`` is then True. The trailing foot is not judged for ``IMPACT_GRACE_TIME`` = 0.02 s
      after a heel strike, while it unloads;
    - ``"zmp"``: a stance foot has rotated more than ``FOOT_ROTATION_LIMIT`` = 0.1 rad about its toe or heel (the
      rear foot of a double support may rise on its toe: that is the push-off), or the centre of pressure stays
      outside the support polygon for more than ``ZMP_GRACE_TIME`` = 0.02 s (the compass twin's couples against
      its virtual foot);
    - ``"diverged"``: the state is not finite, a hinge turns more than half a revolution per MuJoCo timestep (the
      root faster than that many leg lengths a second), or MuJoCo's solver reported a bad acceleration; that step
      returns the observation and ``info`` of the last state before it.
    A foot leaving the ground is physics here, not a fall: ``"lift_off"`` never occurs. Truncated by ``TimeLimit``
    (``max_episode_steps`` of the registration).

    ## Arguments
    Physical parameters left ``None`` take the walker's default (``biped_envs.mujoco``); one the walker does not
    have raises ``ValueError``, as does any value out of range.

    | Parameter | Default | Description |
    |-----------|---------|-------------|
    | ``walker`` | ``"footed"`` | ``"compass"``, ``"footed"``, ``"knee"``, ``"torso"`` |
    | ``task`` | ``"Walk"`` | ``"Passive"``, ``"Walk"``, ``"Start"`` (not for the compass), ``"Recover"`` |
    | ``slope`` | task's (3° Passive, else 0) | ground slope γ (rad), downhill positive |
    | ``init_state`` | ``None`` | exact start gait state |
    | ``hip_mass`` | 10 | kg, point mass at the hip |
    | ``leg_mass`` / ``leg_com`` | 5 / 0.5 | compass, footed: kg; m, of the leg mass from the foot |
    | ``thigh_mass`` / ``shank_mass`` / ``knee_height`` | 0.25 / 0.25 / 0.5 | knee, torso: kg, kg, m above the ankle |
    | ``leg_length`` | 1.0 | m, ankle to hip |
    | ``foot_mass`` | 0.05 (footed), 2 (knee, torso) | kg, at mid-sole |
    | ``foot_length`` / ``ankle_from_heel`` | 0.30 / 0.15 (footed; compass: virtual), 0.30 / 0.10 (knee, torso) | m |
    | ``torso_mass`` / ``torso_length`` | 5 / 0.5 | torso: kg at the end of a link of m |
    | ``friction`` | 0.8 | Coulomb coefficient of the foot contacts (μs, thesis Table 6.1) |
    | ``dt`` | 0.01 | control step (s): ``round(dt / 0.002)`` MuJoCo steps of equal length |
    | ``max_hip_torque`` / ``max_ankle_torque`` | 30 / 30 | N·m |
    | ``max_knee_torque`` / ``max_torso_torque`` | 30 / 30 | N·m |
    | ``render_mode`` | ``None`` | ``"rgb_array"``, ``"depth_array"`` or ``"human"``, from the camera tracking the hip |
    | ``width`` / ``height`` | 480 / 480 | rendered image size (pixels) |
    | ``**task_kwargs`` | | the task's parameters (``reward_version``, ``target_speed``, reward weights, ...) |

    ``params`` is the analytic ``CompassGaitParams`` closest to the walker (for rules that read the model): the
    same masses, lengths, foot and friction for the compass and footed walkers (their feet taken massless); for the
    knee and torso walkers the straight-kneed walker with each leg's thigh, shank and foot masses lumped into one
    leg mass at their centre of mass, and the torso's mass lumped into the hip.

    ## Version History
    * v1: rewards that order episodes as success does (the tasks' ``reward_version`` 1): no alive bonus, so that
      standing still (0) earns no more than a start that walks a few steps and falls, and a success the most;
      ``Start`` also asks for ``Walk``'s mean speed (half the target). Dynamics unchanged.
    * v0: initial version: an alive bonus every control step (standing still returns 200 on level ground).
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 100}

    def __init__(self, walker: str = "footed", task: str | Task = "Walk", slope: float | None = None,
                 init_state=None, *, hip_mass: float | None = None, leg_mass: float | None = None,
                 leg_length: float | None = None, leg_com: float | None = None, thigh_mass: float | None = None,
                 shank_mass: float | None = None, knee_height: float | None = None,
                 foot_mass: float | None = None, foot_length: float | None = None,
                 ankle_from_heel: float | None = None, torso_mass: float | None = None,
                 torso_length: float | None = None, friction: float | None = None, dt: float = 0.01,
                 max_hip_torque: float = 30.0, max_ankle_torque: float = 30.0, max_knee_torque: float = 30.0,
                 max_torso_torque: float = 30.0, render_mode: str | None = None, width: int = 480,
                 height: int = 480, **task_kwargs: Any) -> None:
        if walker not in WALKERS:
            raise ValueError(f"walker must be one of {list(WALKERS)}, got {walker!r}")
        check_task_kwargs(type(self), task, task_kwargs)
        width, height = check_image_size(width, height)
        self.task = task if isinstance(task, Task) else make_task(task, **task_kwargs)
        check_task_instance_kwargs(task, task_kwargs)
        if walker == "compass" and self.task.name in TASKS_NEEDING_FEET:
            raise ValueError(f"task {self.task.name!r} needs feet to stand on: use walker='footed', 'knee' or "
                             "'torso'")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                             f"got {render_mode!r}")
        self._control_dt = check_range("dt", dt, 0.0, 0.1, low_open=True)
        slope = check_range("slope", self.task.default_slope if slope is None else slope, -math.pi / 4,
                            math.pi / 4)
        given = dict(hip_mass=hip_mass, leg_mass=leg_mass, leg_length=leg_length, leg_com=leg_com,
                     thigh_mass=thigh_mass, shank_mass=shank_mass, knee_height=knee_height, foot_mass=foot_mass,
                     foot_length=foot_length, ankle_from_heel=ankle_from_heel, torso_mass=torso_mass,
                     torso_length=torso_length, friction=friction)
        given = {name: value for name, value in given.items() if value is not None}
        allowed = PHYSICAL_PARAMETERS[walker] + (COMPASS_VIRTUAL_FOOT if walker == "compass" else ())
        for name in given:
            if name not in allowed:
                raise ValueError(f"{name} is not a parameter of the {walker} walker; it has {sorted(allowed)}")
        virtual_foot = {name: given.pop(name) for name in COMPASS_VIRTUAL_FOOT if walker == "compass" and name in given}
        self.walker_kind = walker
        self.walker_params = make_params(walker, **given)
        self.params = _equivalent_analytic_params(self.walker_params, slope, virtual_foot)
        hip_limit = check_range("max_hip_torque", max_hip_torque, 0.0, 1e4)
        ankle_limit = check_range("max_ankle_torque", max_ankle_torque, 0.0, 1e4)
        knee_limit = check_range("max_knee_torque", max_knee_torque, 0.0, 1e4)
        torso_limit = check_range("max_torso_torque", max_torso_torque, 0.0, 1e4)
        self._torque_limits = np.array([hip_limit, ankle_limit, ankle_limit, knee_limit, knee_limit,
                                        torso_limit][:N_ACTION[walker]])
        # The rule baselines read these two (rule_baselines/base.py), as they do on CompassGaitEnv.
        self._init_state = None if init_state is None else validated_gait_state(init_state)
        self._pending_init_state = self._init_state
        self._slope = slope
        self.task.weight_length = self.walker_params.total_mass * GRAVITY * self.walker_params.leg_length

        frame_skip = max(1, round(self._control_dt / DEFAULT_TIMESTEP))
        self._timestep = self._control_dt / frame_skip
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self._control_dt))}
        observation_space = spaces.Box(-np.inf, np.inf, shape=(N_OBS[walker],), dtype=np.float64)
        MujocoEnv.__init__(self, str(ASSETS_DIR / f"{walker}.xml"), frame_skip, observation_space,
                           render_mode=render_mode, width=width, height=height, camera_name="track")
        self.action_space = spaces.Box(-1.0, 1.0, shape=(N_ACTION[walker],), dtype=np.float32)
        self._index_joints()
        self._reset_bookkeeping()

    # --- construction ---------------------------------------------------------------------------------------
    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The model and data of the ``biped_envs.mujoco`` walker built from the validated parameters."""
        self.walker = MujocoWalker(self.walker_kind, self.walker_params, slope=self._slope,
                                   control_dt=self._control_dt, timestep=self._timestep)
        model = self.walker.model
        # As MujocoEnv does: grow the offscreen framebuffer to the requested image size.
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, self.walker.data

    def _index_joints(self) -> None:
        """Addresses of the joints whose angles make the foot pitches, knees and torso (all hinges about +y)."""
        m, w = self.model, self.walker
        joint = m.joint
        rooty, hip = joint("rooty"), joint("hip")
        chains = [[rooty], [rooty, hip]]  # each side's leg pitch: leg a is welded to the hip body
        if w.has_knees:
            self._knee_q = [int(joint(f"knee_{s}").qposadr[0]) for s in "ab"]
            self._knee_v = [int(joint(f"knee_{s}").dofadr[0]) for s in "ab"]
            for side, s in enumerate("ab"):
                chains[side].append(joint(f"knee_{s}"))
        if w.has_torso:
            self._torso_q = [int(rooty.qposadr[0]), int(joint("torso").qposadr[0])]
            self._torso_v = [int(rooty.dofadr[0]), int(joint("torso").dofadr[0])]
        if w.has_feet:
            for side, s in enumerate("ab"):
                chains[side].append(joint(f"ankle_{s}"))
        self._pitch_q = [[int(j.qposadr[0]) for j in chain] for chain in chains]
        self._pitch_v = [[int(j.dofadr[0]) for j in chain] for chain in chains]
        ground_geoms = ["hip"] + (["torso_mass"] if w.has_torso else [])
        self._hip_geoms = [(m.geom(name).id, float(m.geom_size[m.geom(name).id, 0])) for name in ground_geoms]
        self._slip_load = TOE_SLIP_MIN_LOAD * self.walker_params.total_mass * GRAVITY
        self._slip_friction = SLIP_FRICTION_FRACTION * self.params.friction
        self._zmp_grace_steps = max(1, math.ceil(ZMP_GRACE_TIME / self._control_dt - 1e-9))
        self._impact_grace_steps = max(1, math.ceil(IMPACT_GRACE_TIME / self._control_dt - 1e-9))
        self._torque_limit_list = self._torque_limits.tolist()
        self._action_shape = self.action_space.shape
        # A divergence (``_diverged``): hinge rates (rad/s) and root speeds (m/s) MuJoCo's timestep resolves.
        self._max_rate = rate_limit(self._timestep)
        self._max_speed = self._max_rate * self.walker_params.leg_length
        self._bind_views()

    def _bind_views(self) -> None:
        """Views into MjData, fetched once: each attribute access through the bindings costs about a microsecond.
        Fetched again for a copy (``__setstate__``): a pickled or deep-copied view is an array of its own."""
        d = self.data
        self._qpos, self._qvel, self._geom_xpos = d.qpos, d.qvel, d.geom_xpos
        self._bad_acceleration = d.warning[mujoco.mjtWarning.mjWARN_BADQACC]

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for name in ("_qpos", "_qvel", "_geom_xpos", "_bad_acceleration"):
            del state[name]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind_views()

    def _reset_bookkeeping(self) -> None:
        self._time = 0.0
        self._x_offset = 0.0
        self._steps_taken = 0
        self._work = 0.0
        self._fall_reason = ""
        self._slipped = False
        self._heel_struck = False
        self._zmp_outside_steps = 0
        self._steps_since_heel_strike = self._impact_grace_steps
        self._post_impact = np.zeros(4)
        self._read_state()
        self._read_contacts()
        # The start counts as a landing: a trailing foot that starts on the ground while moving is lifting off.
        self._on_ground = (False, False)
        self._start_x = self._hip_x()

    # --- Gymnasium API ----------------------------------------------------------------------------------------
    @property
    def torque_limits(self) -> np.ndarray:
        """The torque (N·m) that an action of 1 commands, per action entry (a copy)."""
        return self._torque_limits.copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._pending_init_state = self._init_state
        if options is not None and options.get("init_state") is not None:
            self._pending_init_state = validated_gait_state(options["init_state"])
        observation, info = super().reset(seed=seed, options=options)
        self._last = observation.copy(), info
        return observation, info

    def reset_model(self) -> np.ndarray:
        init_state = self._pending_init_state
        start = Start(gait_state=init_state) if init_state is not None else self.task.sample_start(self.np_random)
        self.task.reset_disturbances(self.np_random)
        if start.gait_state is not None:
            self.walker.set_gait_state(*(float(v) for v in start.gait_state))
        else:
            self.walker.set_rest_pose(float(start.rest_half_angle))
        self._reset_bookkeeping()
        # Before the first heel strike the "last post-impact state" is the start.
        self._post_impact = self.walker.gait_state()
        return self._observation()

    def _get_reset_info(self) -> dict[str, Any]:
        return self._info({})

    def step(self, action):
        clipped = self._clipped_action(action)
        torques = [a * limit for a, limit in zip(clipped, self._torque_limit_list)]
        w, dt = self.walker, self._control_dt
        if w.has_torso:
            w.apply_torques(*torques[:3], stance_knee=torques[3], swing_knee=torques[4], torso=torques[5])
        elif w.has_knees:
            w.apply_torques(*torques[:3], stance_knee=torques[3], swing_knee=torques[4])
        else:
            w.apply_torques(*torques)
        w.apply_push(float(self.task.push_force(self._time, self.np_random)), dt)
        x_before = self._hip_x()
        was_on_ground = self._on_ground
        w.step()
        self._read_state()
        if self._diverged():
            return self._diverged_step(np.array(clipped), dt)
        self._time += dt
        self._work += w.step_positive_work
        self._heel_struck = w.heel_strike
        self._steps_since_heel_strike += 1
        if w.heel_strike:
            self._steps_since_heel_strike = 0
            self._steps_taken += 1
            self._post_impact = w.gait_state()
            if self.task.stop_at_heel_strike(self.np_random):
                self._full_stop()
        self._read_contacts()
        observation = self._observation()
        if not self._fall_reason:
            self._fall_reason = self._fall(was_on_ground)
        fallen = bool(self._fall_reason)
        outcome = StepOutcome(dx=self._hip_x() - x_before, dt=dt, positive_work=w.step_positive_work,
                              action=np.array(clipped), fallen=fallen)
        terms = self.task.reward_terms(outcome)
        reward = float(sum(terms.values()))
        if self.render_mode == "human":
            self.render()
        info = self._info(terms)
        self._last = observation.copy(), info
        return observation, reward, fallen, False, info

    def _clipped_action(self, action) -> list[float]:
        """``checked_action(action, shape)`` as a list of floats: the same numbers, and for the usual action (a
        finite float array of the action's shape) without the arrays its checks make."""
        if type(action) is np.ndarray and action.dtype in _FLOAT_DTYPES and action.shape == self._action_shape:
            values = action.tolist()
            if math.isfinite(sum(values)):
                return [-1.0 if a < -1.0 else 1.0 if a > 1.0 else a for a in values]
        return checked_action(action, self._action_shape).tolist()

    def _read_state(self) -> None:
        """The MuJoCo state as plain lists, read once per step: what the step reads of it is scalar."""
        self._q, self._v = self._qpos.tolist(), self._qvel.tolist()

    def _diverged(self) -> bool:
        """The step left the states MuJoCo's timestep resolves: a position or rate is not finite, a hinge turns
        faster than ``arguments.rate_limit`` of the timestep (the root faster than that many leg lengths a
        second), or MuJoCo's solver reported a bad acceleration."""
        v = self._v
        if not math.isfinite(sum(self._q) + sum(v)) or self._bad_acceleration.number:
            return True
        return max(abs(v[0]), abs(v[1])) > self._max_speed or max(map(abs, v[2:])) > self._max_rate

    def _diverged_step(self, action: np.ndarray, dt: float):
        """The step that diverged: it ends the episode where the walker last was (the observation and info of the
        last step or the reset, fallen with reason ``"diverged"``), scored as a fall in place: no progress, no
        work. MuJoCo's data stays as the step left it, until the reset."""
        observation, info = self._last
        info = {**info, "post_impact_state": info["post_impact_state"].copy()}  # a new info, as every step's
        self._time += dt
        self._fall_reason = "diverged"
        self._heel_struck = self._slipped = False
        terms = self.task.reward_terms(StepOutcome(dx=0.0, dt=dt, positive_work=0.0, action=action, fallen=True))
        summary = EpisodeSummary(fallen=True, steps_taken=info["steps_taken"], at_rest=False,
                                 distance=info["distance"], duration=self._time)
        info = {**info, "heel_strike": False, "slip": False, "fallen": True, "fall_reason": "diverged",
                **{"reward_" + name: float(value) for name, value in terms.items()},
                "is_success": bool(self.task.is_success(summary))}
        self._last = observation, info
        return observation.copy(), float(sum(terms.values())), True, False, info

    def close(self) -> None:
        super().close()
        self.walker.close()

    # --- the walker seen as the analytic walker ---------------------------------------------------------------
    def _hip_x(self) -> float:
        return self._x_offset + float(self._qpos[0])

    def _full_stop(self) -> None:
        """A full stop at this heel strike: at rest on both feet at the stance width of the strike, in place."""
        w = self.walker
        theta_st, theta_sw = w.gait_state()[:2]
        stance = 0 if w.stance_leg == "a" else 1
        # set_rest_pose puts the stance foot at x = 0: the offset keeps the walker where it stopped.
        self._x_offset += w.ankle_x()[stance]
        w.set_rest_pose(0.5 * (theta_sw - theta_st), w.stance_leg)
        self._read_state()

    def _read_contacts(self) -> None:
        """Contacts and phase after a step, shared by the observation, the falls and ``info``."""
        w = self.walker
        self._stance = 0 if w.stance_leg == "a" else 1
        self._contacts = w.foot_contacts()  # (stance, trailing)
        stance, trailing = self._contacts
        self._double = stance.in_contact and trailing.in_contact
        ankle_x = w.ankle_x()
        # The rear foot on its toe: all its contact points lie ahead of its ankle.
        self._heel_raised = (self._double and w.has_feet
                             and trailing.support[0] > ankle_x[1 - self._stance])
        self._on_ground = (stance.in_contact, trailing.in_contact) if self._stance == 0 else (
            trailing.in_contact, stance.in_contact)
        self._zmp = w.zmp()
        if w.has_feet:
            self._zmp_in_support = w.zmp_in_support()
        else:
            self._zmp_in_support = self._inside_virtual_feet(ankle_x[1 - self._stance] - ankle_x[self._stance])

    def _inside_virtual_feet(self, rear_ankle: float) -> bool:
        """The compass twin's ZMP against its virtual feet: [−heel, toe] about each loaded ankle (the analytic
        walker's support polygon)."""
        stance, trailing = self._contacts
        heel, toe = self.params.ankle_from_heel, self.params.toe_length
        if not stance.in_contact and not trailing.in_contact:
            return False
        low = min(0.0 if stance.in_contact else math.inf, rear_ankle if trailing.in_contact else math.inf) - heel
        high = max(0.0 if stance.in_contact else -math.inf, rear_ankle if trailing.in_contact else -math.inf) + toe
        return low <= self._zmp <= high

    def _foot_pitch(self, side: int) -> tuple[float, float]:
        """World pitch of a foot (heel raised > 0) and its rate: the sum of the hinge angles down to it."""
        q, v = self._q, self._v
        return sum([q[i] for i in self._pitch_q[side]]), sum([v[i] for i in self._pitch_v[side]])

    def _observation(self) -> np.ndarray:
        w = self.walker
        pitch, pitch_rate = self._foot_pitch(1 - self._stance) if self._double and w.has_feet else (0.0, 0.0)
        values = w.gait_state_list()
        values += (pitch, pitch_rate, 1.0 if self._double else 0.0, 1.0 if self._heel_raised else 0.0)
        if w.has_knees:
            q, v = self._q, self._v
            st, sw = self._stance, 1 - self._stance
            values += (q[self._knee_q[st]], q[self._knee_q[sw]], v[self._knee_v[st]], v[self._knee_v[sw]])
        if w.has_torso:
            q, v = self._q, self._v
            (tq, jq), (tv, jv) = self._torso_q, self._torso_v
            values += (q[tq] + q[jq], v[tv] + v[jv])
        return np.array(values)

    def _fall(self, was_on_ground: tuple[bool, bool]) -> str:
        """The fall reason after a step, ``""`` if the walker is still up (class docstring, Episode End)."""
        w = self.walker
        for geom, radius in self._hip_geoms:
            if self._geom_xpos[geom, 2] - radius < HIP_GROUND_CLEARANCE:
                return "hip_ground"
        stance, trailing = self._contacts
        trailing_judged = self._steps_since_heel_strike >= self._impact_grace_steps
        for side, contact in zip((self._stance, 1 - self._stance), self._contacts):
            if (contact.in_contact and was_on_ground[side] and contact.normal_force > self._slip_load
                    and contact.slip_speed > SLIP_SPEED and (side == self._stance or trailing_judged)
                    and abs(contact.tangential_force) >= self._slip_friction * contact.normal_force):
                self._slipped = True
                return "slip"
        if w.has_feet and not self._heel_struck:
            if stance.in_contact and abs(self._foot_pitch(self._stance)[0]) > FOOT_ROTATION_LIMIT:
                return "zmp"
            if self._double and self._foot_pitch(1 - self._stance)[0] < -FOOT_ROTATION_LIMIT:
                return "zmp"  # the rear foot tipped onto its heel: its centre of pressure passed the heel
        loaded = stance.in_contact or trailing.in_contact
        self._zmp_outside_steps = self._zmp_outside_steps + 1 if loaded and not self._zmp_in_support else 0
        if self._zmp_outside_steps > self._zmp_grace_steps:
            return "zmp"
        return ""

    def _at_rest(self) -> bool:
        vx, vz = self._v[0], self._v[1]
        return self._double and not self._heel_raised and vx * vx + vz * vz < AT_REST_SPEED ** 2

    def episode_summary(self) -> EpisodeSummary:
        return EpisodeSummary(fallen=bool(self._fall_reason), steps_taken=self._steps_taken,
                              at_rest=self._at_rest(), distance=self._hip_x() - self._start_x,
                              duration=self._time)

    def _cost_of_transport(self, distance: float) -> float:
        """docs/conventions.md: positive work / (m_total g · distance); 0 before any work, inf for work without
        travel. The scalar case of ``biped_envs.envs.compass_gait.cost_of_transport``, six times cheaper."""
        if distance > 0.0:
            return self._work * self.walker_params.leg_length / (self.task.weight_length * distance)
        return 0.0 if self._work == 0.0 else math.inf

    def _info(self, terms: dict) -> dict[str, Any]:
        summary = self.episode_summary()
        info = {
            "x_position": self._hip_x(),
            "x_velocity": self._v[0],
            "distance": summary.distance,
            "steps_taken": self._steps_taken,
            "heel_strike": self._heel_struck,
            "post_impact_state": self._post_impact.copy(),
            "phase": "double" if self._double else "single",
            "zmp": self._zmp,
            "zmp_in_support": bool(self._zmp_in_support),
            "slip": self._slipped,
            "fallen": summary.fallen,
            "fall_reason": self._fall_reason,
            "positive_work": self._work,
            "cot": self._cost_of_transport(summary.distance),
        }
        for name, value in terms.items():
            info["reward_" + name] = float(value)
        info["is_success"] = bool(self.task.is_success(summary))
        return info


def _equivalent_analytic_params(p, slope: float, virtual_foot: dict) -> CompassGaitParams:
    """The analytic compass gait closest to the MuJoCo walker ``p`` (class docstring, Arguments)."""
    if p.kind == "compass":
        return CompassGaitParams(hip_mass=p.hip_mass, leg_mass=p.leg_mass, leg_length=p.leg_length,
                                 leg_com=p.leg_com, gravity=GRAVITY, slope=slope, friction=p.friction,
                                 **virtual_foot)
    if p.kind == "footed":
        return CompassGaitParams(hip_mass=p.hip_mass, leg_mass=p.leg_mass, leg_length=p.leg_length,
                                 leg_com=p.leg_com, gravity=GRAVITY, slope=slope, foot_length=p.foot_length,
                                 ankle_from_heel=p.ankle_from_heel, friction=p.friction)
    # Knee walkers, straight-kneed: thigh (its middle knee_height + thigh/2 above the ankle), shank (its middle
    # knee_height/2 up) and foot (at the ankle) make one leg mass; the torso's mass joins the hip.
    leg_mass = p.thigh_mass + p.shank_mass + p.foot_mass
    leg_com = (p.thigh_mass * (p.knee_height + 0.5 * p.thigh_length) + p.shank_mass * 0.5 * p.knee_height) / leg_mass
    hip_mass = p.hip_mass + getattr(p, "torso_mass", 0.0)
    return CompassGaitParams(hip_mass=hip_mass, leg_mass=leg_mass, leg_length=p.leg_length, leg_com=leg_com,
                             gravity=GRAVITY, slope=slope, foot_length=p.foot_length,
                             ankle_from_heel=p.ankle_from_heel, friction=p.friction)
