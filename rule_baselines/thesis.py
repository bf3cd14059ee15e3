"""Rule ``thesis``: the composite controller of ch. 7.1.1 — the guidelines plus rules 1 and 2 as one state machine.

The thesis' rule, phase by phase (read from the observation alone), beside its text (:meth:`ThesisPolicy.torques`):

- **standing / push-off** (both feet down). Rule 1: "apply constant angular velocity at the ankle till the front
  leg crosses vertical and the projection of walker CoM crosses front ankle"; eq. 7.1: no slip. Here: the rear
  ankle's rate servo to ``ankle_rate``, shrunk into both friction cones (rule_baselines.push_off.PushOffLaw).
- **standing in a stance narrower than the toe**. Guideline 4: "the support will be shifted to front leg". Here: the
  front ankle moves the weight onto the front foot, then the rear leg lifts.
- **lift-off** (rule 1 done). Guideline 4: "it will be easy to lift the rear leg". Here: the rear toe is lifted,
  the hip starts the swing, inside the front foot's friction cone.
- **single support**. Rule 2: "the swing leg is brought forward quickly"; "damper can be used at the stance leg
  ankle to slow down falling"; "ankle push-off helps". Here: the hip servoes the swing leg to −``step_angle``; the
  stance ankle regulates the energy to ``target_energy`` (pushing while short of it, damping while above), its
  centre of pressure inside the foot (guideline 5).
- **stopped on both feet**. Rule 1: "when walker is stuck in zero KE position but standing". Here: rule 1 again.

The energy target defaults to the post-impact energy of the 4° virtual-slope gait of ch. 4.2.1, a gait the walker
is known to sustain. Torques change only through the state, so they stay continuous within each phase (guideline 6).

Our extensions, for walkers the thesis' own model does not cover, are named pieces (:data:`EXTENSIONS`, one method
or class each), on by default per walker as that table says; ``extensions=`` switches them, ``extensions=()`` is
the thesis' rule as printed. docs/rules/thesis_extensions.md has, for each, the failure it answers, its measured
effect and the command that measures it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from biped_envs.models.params import check_range
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE
from rule_baselines.base import OBS_DTH_ST, OBS_DTH_SW, OBS_TH_ST, OBS_TH_SW, OBS_TORSO, WALKER_KINDS, RulePolicy
from rule_baselines.knee_thesis import IDLE, KneeKickGuard, KneeModelView, KneePushOffLaw, KneeReStep
from rule_baselines.model_view import PUSH_OFF, REST, SINGLE, ModelView
from rule_baselines.push_off import (
    PushOffLaw,
    SwingLaw,
    ankle_torque_inside_foot,
    hip_torque_inside_cone,
    toe_lift_torque,
    weight_shift_torque,
)

#: The thesis rule's extensions and whether each is on by default, per walker (columns: ``WALKER_KINDS``);
#: None: it cannot apply to that walker (it acts on knees or a torso the walker has not).
EXTENSIONS: dict[str, tuple[bool | None, ...]] = {
    #                          analytic compass footed  knee   torso
    "vault_guard":             (True,   True,  True,  True,  True),   # no stance-ankle brake that stalls the vault
    "vault_push":              (False,  True,  True,  True,  True),   # stance ankle pushes while it cannot vault
    "heel_strike_in_progress": (True,   True,  True,  True,  True),   # both feet down while moving: walk on
    "impact_settling":         (False,  True,  True,  True,  True),   # no hip torque just after a soft impact
    "longer_steps":            (False,  True,  True,  True,  True),   # step_angle long_step_angle
    "retraction":              (False,  False, False, False, False),  # swing foot lands nearly at rest
    "heel_assist":             (True,   True,  True,  True,  True),   # front ankle lowers the push-off onset
    "roll_back":               (True,   True,  True,  True,  True),   # step behind when it cannot vault
    "roll_back_ankle_work":    (False,  False, False, True,  False),  # ... counting the stance ankle's work
    "front_foot_load":         (None,   None,  None,  True,  True),   # push-off keeps the front foot loaded
    "early_lift_off":          (None,   None,  None,  True,  True),   # lift off once the front leg can vault
    "torso_lean":              (None,   None,  None,  None,  True),   # lean forward to start
    "re_step":                 (None,   None,  None,  True,  True),   # step out of a stance narrower than the toe
    "kick_guard":              (None,   None,  None,  True,  False),  # bound the hip while the swing knee is kicked
}

#: Torso walkers in a stance narrower than the toe push off once the torso has leaned this fraction of ``start_lean``.
LEAN_READY = 0.8


def default_extensions(kind: str) -> frozenset[str]:
    """The extensions on by default on the walker ``kind`` (one of ``WALKER_KINDS``)."""
    column = WALKER_KINDS.index(kind)
    return frozenset(name for name, on in EXTENSIONS.items() if on[column])


def resolve_extensions(kind: str, extensions: Iterable[str] | Mapping[str, bool] | None) -> frozenset[str]:
    """The extensions a thesis rule on walker ``kind`` uses: the defaults (None), the defaults with some switched
    (a mapping name → on), or exactly those named (an iterable of names; ``()``: the thesis' rule as printed)."""
    if isinstance(extensions, str):
        raise ValueError(f"extensions must be a collection of names or a mapping name -> bool, got {extensions!r}")
    names = set() if extensions is None else set(extensions)
    unknown = names - EXTENSIONS.keys()
    if unknown:
        raise ValueError(f"extensions: unknown {sorted(unknown)}; each must be one of {list(EXTENSIONS)}")
    if extensions is None:
        chosen = set(default_extensions(kind))
    elif isinstance(extensions, Mapping):
        if not all(isinstance(on, bool) for on in extensions.values()):
            raise ValueError(f"extensions: each value must be True or False, got {dict(extensions)}")
        chosen = (set(default_extensions(kind)) | {n for n, on in extensions.items() if on}) - {
            n for n, on in extensions.items() if not on}
    else:
        chosen = names
    column = WALKER_KINDS.index(kind)
    impossible = sorted(name for name in chosen if EXTENSIONS[name][column] is None)
    if impossible:
        raise ValueError(f"extensions {impossible} cannot apply to the {kind} walker (no knees or no torso)")
    return frozenset(chosen)


class ThesisPolicy(RulePolicy):
    """The composite rule (module docstring) with the walker's default extensions, or those ``extensions`` names.

    Rule parameters: ``step_angle`` (rad), ``hip_stiffness`` / ``hip_damping`` (rule 2's hip servo),
    ``energy_gain`` (N·m/J) and ``target_energy`` (J) of the stance ankle, ``ankle_rate`` (rad/s) and
    ``rate_gain`` of rule 1, ``friction_margin`` and ``zmp_margin`` (fractions of the friction cone and of the
    foot). Extension parameters (used while the extension is on): ``vault_reserve`` (J, vault guard),
    ``vault_gain`` (N·m/J, vault push; default ``energy_gain``), ``rest_rate`` and ``heel_strike_rate`` (rad/s,
    heel strike in progress), ``impact_settle_time`` (s), ``long_step_angle`` (rad), ``rollback_ankle_work``,
    ``front_load`` (fraction of the weight), ``lift_reserve`` (J), ``start_lean`` (rad), ``restep_half_angle``
    (rad), ``kick_hip_limit`` (N·m).
    """

    name = "thesis"

    def __init__(self, env, extensions: Iterable[str] | Mapping[str, bool] | None = None, step_angle: float = 0.25,
                 hip_stiffness: float = 150.0, hip_damping: float = 15.0, energy_gain: float = 20.0,
                 target_energy: float | None = None, ankle_rate: float = 1.0, rate_gain: float = 40.0,
                 friction_margin: float = 0.9, zmp_margin: float = 0.8, vault_reserve: float = 2.0,
                 vault_gain: float | None = None, rest_rate: float = 0.05, heel_strike_rate: float = 0.75,
                 impact_settle_time: float = 0.04, long_step_angle: float = 0.3, rollback_ankle_work: float = 1.0,
                 front_load: float = 0.15, lift_reserve: float = 1.0, start_lean: float = 0.3,
                 restep_half_angle: float = 0.3, kick_hip_limit: float = 25.0) -> None:
        super().__init__(env)
        self.extensions = resolve_extensions(self.walker_kind, extensions)
        on = self.extensions.__contains__
        # MuJoCo's impacts take milliseconds; the analytic ones are instantaneous.
        self.soft_impacts = self.walker_kind != "analytic"
        self.view = (ModelView(self.params) if self.limbs is None
                     else KneeModelView(self.params, env.unwrapped.walker_params, self.limbs))
        check_range("front_load", front_load, 0.0, 0.5)
        check_range("lift_reserve", lift_reserve, 0.0, 1e3)
        if self.limbs is not None:
            self.push = KneePushOffLaw(self.view, ankle_rate, rate_gain, friction_margin,
                                       front_load=front_load if on("front_foot_load") else None,
                                       lift_reserve=lift_reserve if on("early_lift_off") else None)
        else:
            self.push = PushOffLaw(self.view, ankle_rate, rate_gain, friction_margin)
        check_range("step_angle", step_angle, 0.0, 1.2, low_open=True)
        check_range("long_step_angle", long_step_angle, 0.0, 1.2, low_open=True)
        self.swing = SwingLaw(long_step_angle if on("longer_steps") else step_angle, hip_stiffness, hip_damping,
                              retract=on("retraction"))
        settle = check_range("impact_settle_time", impact_settle_time, 0.0, 1.0)
        self.settle_steps = int(round(settle / env.unwrapped.dt)) if on("impact_settling") else 0
        # Memory (SB3's state): the leg angles of the last control step and the steps since the last heel strike
        # (impact settling), and the re-step's stage.
        self.memory_size = 3 if self.settle_steps else 0
        check_range("restep_half_angle", restep_half_angle, 0.0, 0.6, low_open=True)
        self.restep = None
        if on("re_step"):
            self.restep = KneeReStep(self.view, self.limbs, self.swing, self.push, restep_half_angle, zmp_margin,
                                     friction_margin)
            self.memory_size = 4
        check_range("kick_hip_limit", kick_hip_limit, 0.0, 1e3)
        self.kick_guard = KneeKickGuard(kick_hip_limit) if on("kick_guard") else None
        self.start_lean = check_range("start_lean", start_lean, 0.0, 0.8)
        self.energy_gain = check_range("energy_gain", energy_gain, 0.0, 1e4)
        self.zmp_margin = check_range("zmp_margin", zmp_margin, 0.0, 1.0, low_open=True)
        self.vault_reserve = check_range("vault_reserve", vault_reserve, -1e6, 1e6)
        self.rest_rate = check_range("rest_rate", rest_rate, 0.0, 1e3)
        self.heel_strike_rate = check_range("heel_strike_rate", heel_strike_rate, 0.0, 1e3)
        self.vault_gain = check_range("vault_gain", self.energy_gain if vault_gain is None else vault_gain, 0.0, 1e4)
        self.rollback_ankle_work = check_range("rollback_ankle_work", rollback_ankle_work, 0.0, 10.0)
        if target_energy is None:
            target_energy = self._energy_of(THESIS_VIRTUAL_SLOPE_STATE)
        self.target_energy = check_range("target_energy", target_energy, 0.0, 1e6)

    def _energy_of(self, gait_state) -> float:
        obs = np.zeros(8)
        obs[[OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW]] = gait_state
        self.view.load(obs)
        return self.view.energy()

    # ------------------------------------------------------------------------------------ the thesis' rule
    def torques(self, obs: np.ndarray) -> np.ndarray:
        """Ch. 7.1.1 by phase (module docstring's table); the extensions act inside the named methods."""
        phase = self.view.load(obs)
        if phase != SINGLE and self.heel_strike_in_progress(obs, phase):
            return np.zeros(3) if self.soft_impacts else self.lift_off(obs, phase)
        if phase == SINGLE:
            return self.rule_2(obs)
        if self.push.finished(obs):
            return self.lift_off(obs, phase)
        if phase == REST and self.push.lifts_front_foot():
            if not self.can_lean(obs):  # guideline 4: the whole weight onto the front foot
                return np.array([0.0, weight_shift_torque(self.view), 0.0])
            if obs[OBS_TORSO] < LEAN_READY * self.start_lean:
                return np.zeros(3)  # torso lean: it replaces the weight shift, and rule 1 waits for it
        front = self.heel_assist(obs, phase)
        return np.array([0.0, front, self.push.rear_ankle_torque(obs, phase, stance_ankle=front)])  # rule 1

    def rule_2(self, obs: np.ndarray) -> np.ndarray:
        """Single support: the hip swings the leg to its target, the stance ankle regulates the energy."""
        wanted = self.energy_gain * (self.target_energy - self.view.energy())
        wanted = self.vault_push(obs, self.vault_guard(obs, wanted))
        hip = self.swing_hip_torque(obs)
        if self.kick_guard is not None:
            hip = self.kick_guard.hip_torque(obs, hip)
        return np.array([hip, ankle_torque_inside_foot(self.view, hip, wanted, self.zmp_margin), 0.0])

    def lift_off(self, obs: np.ndarray, phase: str) -> np.ndarray:
        """Rule 1 is done: the rear toe lifts (if its heel is up) and the hip starts the swing; from now on the front
        foot carries everything."""
        hip = self.swing_hip_torque(obs)
        lift = toe_lift_torque(self.view, hip, 0.0) if phase == PUSH_OFF else 0.0
        return np.array([hip, 0.0, lift])

    def swing_hip_torque(self, obs: np.ndarray) -> float:
        """Rule 2's hip servo to :meth:`swing_target`, shrunk until the stance foot's reaction is inside its cone."""
        hip = self.swing.torque(obs, self.swing_target(obs))
        return hip_torque_inside_cone(self.view, hip, 0.0, self.push.friction_margin)

    def swing_target(self, obs: np.ndarray) -> float:
        """Rule 2 puts the swing foot where the walker is falling: ahead, or behind while it rolls back."""
        return self.swing.step_angle if self.rolls_back(obs) else -self.swing.step_angle

    # ---------------------------------------------------------------------------------------- extensions
    def vault_guard(self, obs: np.ndarray, wanted: float) -> float:
        """Vault guard: before mid-stance the stance ankle does not brake while the stance leg alone could not vault
        its foot with ``vault_reserve`` J to spare — the surplus the energy reads sits in the swing leg."""
        if ("vault_guard" in self.extensions and wanted < 0.0 and obs[OBS_TH_ST] < 0.0
                and self.view.stance_vault_margin() < self.vault_reserve):
            return 0.0
        return wanted

    def vault_push(self, obs: np.ndarray, wanted: float) -> float:
        """Vault push: before mid-stance, while the stance leg alone could not vault its foot, the stance ankle pushes
        by ``vault_gain`` times the shortfall (J), or as the energy regulation wants if that is more."""
        if "vault_push" not in self.extensions or self.vault_gain == 0.0 or obs[OBS_TH_ST] >= 0.0:
            return wanted
        shortfall = -self.view.stance_vault_margin()
        return max(wanted, self.vault_gain * shortfall) if shortfall > 0.0 else wanted

    def heel_strike_in_progress(self, obs: np.ndarray, phase: str) -> bool:
        """Heel strike in progress: both feet down, but the walker is walking, not standing or pushing off — its feet
        flat while the legs move (``rest_rate``), or the front leg turning faster than a push-off from rest makes it
        (``heel_strike_rate``). On hard (analytic) impacts a landing after which the stance leg cannot vault its
        foot is a stop, not a step. The rule then walks on: on soft impacts leaving the trailing foot to the
        impact, else lifting its toe."""
        if "heel_strike_in_progress" not in self.extensions:
            return False
        if not self.soft_impacts and self.view.stance_vault_margin() < 0.0:
            return False
        if phase == REST and self.legs_moving(obs):
            return True
        return obs[OBS_DTH_ST] > self.heel_strike_rate

    def legs_moving(self, obs: np.ndarray) -> bool:
        """The legs turn faster than ``rest_rate`` (rad/s, the two rates' magnitudes summed)."""
        return abs(obs[OBS_DTH_ST]) + abs(obs[OBS_DTH_SW]) > self.rest_rate

    def rolls_back(self, obs: np.ndarray) -> bool:
        """Roll-back: before mid-stance the walker's energy (plus the stance ankle's work, with roll-back with the
        ankle's work) is short of vaulting its stance foot: it will fall back, so the swing foot goes behind."""
        if "roll_back" not in self.extensions or obs[OBS_TH_ST] >= 0.0:
            return False
        return self.view.energy() + self.ankle_vault_work(obs) < self.view.vault_energy()

    def ankle_vault_work(self, obs: np.ndarray) -> float:
        """Roll-back with the ankle's work: ``rollback_ankle_work`` times the work the stance ankle can still do
        before mid-stance, pushing at the foot's ZMP limit (the hip idle) over the stance leg's remaining angle."""
        if "roll_back_ankle_work" not in self.extensions or obs[OBS_TH_ST] >= 0.0:
            return 0.0
        push = ankle_torque_inside_foot(self.view, 0.0, 1e6, self.zmp_margin)
        return self.rollback_ankle_work * max(push, 0.0) * -obs[OBS_TH_ST]

    def heel_assist(self, obs: np.ndarray, phase: str) -> float:
        """Heel assist: standing where the push-off's onset is beyond the rear ankle's limit, the front ankle presses
        its heel, which takes load off the rear foot and lowers the onset."""
        if "heel_assist" in self.extensions and phase == REST and self.ankles_cannot_start():
            return min(self.view.heel_assist_torque(self.zmp_margin), self.torque_limits[1])
        return 0.0

    def ankles_cannot_start(self) -> bool:
        """Standing: the push-off's onset torque (from the loaded view) is beyond the rear ankle's limit."""
        return -1.05 * self.view.push_off_onset_torque() > self.torque_limits[2]

    def trailing_foot_leaves(self, obs: np.ndarray) -> bool:
        """Knee walkers: the trailing foot leaves where the straight-legged rule walks on or lifts its toe."""
        phase = self.view.load(obs)
        return phase != SINGLE and (self.heel_strike_in_progress(obs, phase) or self.push.finished(obs))

    def torso_lean(self, obs: np.ndarray) -> float:
        """Torso lean: standing where the ankles cannot start the walker, or where the push-off's onset would lift
        the front foot, the torso leans forward by ``start_lean`` (which moves the centre of mass towards the front
        foot and takes load off the rear one), and stays leaned (once past half of it) until the push-off ends."""
        if not self.can_lean(obs):
            return 0.0
        phase = self.view.load(obs)
        if phase == SINGLE or self.push.finished(obs) or self.heel_strike_in_progress(obs, phase):
            return 0.0
        if obs[OBS_TORSO] > 0.5 * self.start_lean:
            return self.start_lean
        if phase == REST and (self.ankles_cannot_start() or self.push.lifts_front_foot()):
            return self.start_lean
        return 0.0

    def can_lean(self, obs: np.ndarray) -> bool:
        """The torso lean is on (torso walkers only), with a lean to make."""
        return "torso_lean" in self.extensions and self.start_lean > 0.0

    def wants_restep(self, obs: np.ndarray) -> bool:
        """Re-step: standing at rest (flat feet, legs still) where rule 1's onset would lift the front foot."""
        phase = self.view.load(obs)
        if phase != REST or self.legs_moving(obs):
            return False
        return self.push.lifts_front_foot()

    def initial_memory(self) -> np.ndarray:
        # (θ_st and θ_sw at the last control step, control steps since the last heel strike[, re-step stage])
        memory = [0.0, 0.0, float(self.settle_steps)]
        return np.array(memory + [IDLE] if self.restep is not None else memory)

    def limb_torques(self, obs: np.ndarray, leg_torques: np.ndarray, extra: int, memory) -> np.ndarray:
        if self.restep is None or memory is None or memory[3] == IDLE:
            return super().limb_torques(obs, leg_torques, extra, memory)
        return self.restep.limb_torques(obs, leg_torques, memory[3], extra)

    def torques_with_memory(self, obs: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """Impact settling: no hip torque for ``impact_settle_time`` after the legs swap at a heel strike (each
        angle then lies nearer the other leg's previous one; legs passing each other keep their own). Re-step: its
        stage, and its torques while it runs."""
        theta_st, theta_sw = obs[OBS_TH_ST], obs[OBS_TH_SW]
        swapped = abs(theta_st - memory[1]) + abs(theta_sw - memory[0])
        kept = abs(theta_st - memory[0]) + abs(theta_sw - memory[1])
        memory[2] = 0.0 if swapped < kept else memory[2] + 1.0
        memory[0], memory[1] = theta_st, theta_sw
        if self.restep is not None:
            memory[3] = self.restep.stage(obs, memory[3], memory[3] == IDLE and self.wants_restep(obs))
            if memory[3] != IDLE:
                return self.restep.leg_torques(obs, memory[3])
        torques = self.torques(obs)
        if memory[2] < self.settle_steps:
            torques[0] = 0.0
        return torques
