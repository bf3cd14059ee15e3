"""Rule ``thesis``: the composite controller of ch. 7.1.1 — the guidelines plus rules 1 and 2 as one state machine.

Phases, read from the observation alone:
- **standing / push-off** (both feet down): rule 1 — push off with the rear ankle at a constant angular velocity,
  friction-limited, until the front leg has crossed the vertical and the centre of mass has passed the front ankle
  (guideline: the rear foot behind the centre of mass, support then shifts to the front leg). In a stance
  narrower than the toe the onset of a push-off would lift the front foot instead; there the front ankle shifts
  the weight onto the front foot (guideline 4) and the rear leg lifts at once.
- **lift-off**: the rear toe is lifted (the dorsiflexing torque that unloads it, from the model) and the hip
  starts the swing (rule 2), its torque shrunk until the front foot's reaction is inside its friction cone.
- **single support**: rule 2 — the hip servoes the swing leg quickly to −``step_angle`` so that it lands before the
  hip falls (to +``step_angle``, behind, when the walker can no longer vault its stance foot and rolls back); the
  stance ankle regulates the walker's mechanical energy towards ``target_energy`` (pushing while it is short of
  it, damping the fall while above it: the damper of rule 2), always inside the foot's ZMP limits.
- **stopped** (a full stop or a backward fall ends on two flat feet): back to rule 1 — the walker restarts.

The energy target defaults to the post-impact energy of the 4° virtual-slope gait of ch. 4.2.1, a gait the walker
is known to sustain. Torques change only through the state, so they stay continuous within each phase (guideline 6).

Our extensions, each for a walker the thesis' own model does not cover (each entry's numbers were measured against
the rule as it stood when the entry was added; docs/rules_report.md has the rule with all of them):
- **vault guard**: before mid-stance the stance ankle does not brake while the stance leg alone could not vault
  its foot (``vault_reserve``): right after a step the energy surplus sits in the swing leg the hip has just
  accelerated, and braking the stance leg for it stalls the walker before the vertical. With a 0.20 m toe (the
  MuJoCo walkers' feet, ankle 0.10 m from the heel) the ZMP limits allow that brake, and without the guard the
  analytic walker with those feet walks 2 of 10 Walk episodes.
- **vault push** (``vault_gain``, N·m per J; soft impacts only, 0: off): before mid-stance, while the stance leg
  alone could not vault its foot (``stance_vault_margin`` < 0), the stance ankle pushes by ``vault_gain`` times the
  shortfall (inside the foot's ZMP limits, as ever), or as the energy regulation wants if that is more; by
  default the energy regulation's own gain. The total energy the regulation reads counts the swing leg's kinetic
  energy, which the hip has just put there and the next heel strike takes away: while the hip swings the leg
  forward it reads as a surplus, the vault guard then leaves the ankle idle, and the hip's reaction stalls the
  stance leg before the vertical — on the footed MuJoCo walker's Walk gait at 0.09 rad/s and a vault margin of
  −1.5 J every step (0.25 rad/s, −0.9 J with the push; seed 0). A backward push on the hip in that stall reverses
  the walker with its swing foot already ahead or passing the stance foot, and a straight leg cannot step back
  through it: it lands with its feet together and falls. Of the 16 falls of FootedWalkerRecover on seeds 100–149
  without the push, 13 follow a backward push before mid-stance (12 of them through such a feet-together
  landing), 2 a restart after a full stop (a short landing after the lift-off stalls, then a slip), 1 a forward
  push. A 60 N, 0.1 s backward push 0.08 / 0.12 / 0.16 s after a heel strike fells the walker without the vault
  push and not with it (tests/test_rules.py; over 30–60 N and delays 0–0.48 s, 12 of 52 such pushes fell it
  without, 2 with). Success (``scripts/sweep_rule.py --first-seed 100 --settings "{'vault_gain': 0}" "{}"``):
  FootedWalkerRecover 0.68 → 0.90 on seeds 100–149, 0.62 → 0.80 on 150–199; Walk and Start 1.00 either way on
  both; on the report's seeds 0–49, checked once at the end, Recover 0.56 → 0.86, Walk / Start 1.00 / 0.94
  either way. KneeWalkerWalk and TorsoWalkerWalk 1.00 either way, their Start 0.64 / 0.78 either way, their
  Recover 0.10 → 0.16 and 0.62 → 0.64, CompassWalkerRecover (MuJoCo's compass twin) 0.24 → 0.34, its Walk 1.00
  either way (100–149). Over seeds 100–199 the gain gives 0.65 / 0.75 / 0.79 / 0.85 / 0.81 / 0.77 / 0.67 at
  0 / 10 / 15 / 20 / 25 / 30 / 40 (more push slips the foot). Shifting the threshold from a margin of 0 to
  −1 / −0.5 / +0.5 / +1 J gave 0.64 / 0.82 / 0.66 / 0.65: the push changes the gait's heel-strike stance, which
  a full stop keeps, and at +0.5 J 6 of the 16 falls (seeds 100–149) are one and the same failed restart from
  that stance, ending in the identical state. Not on the analytic walker: its instantaneous impact leaves the
  stance leg a shallow stall (0.29 rad/s, −0.4 J), and CompassGaitRecover went 0.92 → 0.93 on seeds 100–199 with
  other seeds falling (no gain shown), so it keeps its results.
- **heel strike in progress**: both feet down while the walker moves (``rest_rate``), or the front leg turning
  faster than any push-off from rest makes it (``heel_strike_rate``), is a heel strike whose trailing foot has not
  left yet — MuJoCo's contacts take milliseconds where the analytic impact is instantaneous: the walker walks on.
  With soft impacts (``soft_impacts``) the hip and the trailing ankle then leave that foot alone: the impact lifts
  it, a hip torque would drag it along the ground and a toe-lifting torque slaps its heel down. On the analytic
  walker a landing too slow for the stance leg to vault its foot (``stance_vault_margin`` < 0) is not walked on:
  it is a stop, and rule 1 restarts the walker (``stop_unvaultable``). Not on MuJoCo's: there the new stance leg
  gains its rate over the impact's milliseconds, the test fires at ordinary landings, and the push-off it starts
  on a moving walker lifts the front foot again and again until a foot tips over (per-step traces of the footed
  Recover falls).
- **impact settling** (``impact_settle_time``, soft impacts only): for 40 ms after a heel strike the hip applies no
  torque. MuJoCo's impact leaves the new stance foot unloaded for 20–50 ms (the contact gives back the
  penetration it took; per-step traces of the footed walker's contact forces showed 25–110 N of its 197 N
  weight), and the swing servo's hip torque would slide it. 40 ms was chosen over 20 and 30 ms on seeds 100–149
  of the footed walker's tasks (``scripts/sweep_rule.py``: success Walk / Start / Recover 0.98 / 0.84 / 0.18 at
  20 ms, 1.00 / 0.84 / 0.18 at 30 ms, 1.00 / 0.88 / 0.46 at 40 ms, before the changes below); the report's seeds
  are 0–49. The rule remembers the leg angles of the last control step and counts the steps since the legs
  last swapped (each angle then lies nearer the other leg's previous one; a swing leg passing the stance leg
  keeps its own): its memory, kept in SB3's ``state`` (``rule_baselines.base``).
- **longer steps on MuJoCo** (``step_angle`` 0.3 rather than 0.25): a Recover task's full stop leaves the walker
  standing at the stance of its last heel strike, and the 0.25 gait struck at half-angle 0.14 — a half-width of
  0.14 m, under the 0.15 m toe, where neither the push-off onset nor the weight shift onto the front foot has any
  margin (the report's restart table). The 0.3 gait strikes at 0.235. Not longer for the knee walkers: their 0.3
  gait strikes at 0.214 (median), where a restart from rest slips, but 0.33 / 0.36 / 0.4 strike at only 0.226 /
  0.242 / 0.259, more spread, and KneeWalkerRecover fell from 0.10 to 0.08 / 0.04 / 0.02 (seeds 100–149); of its
  45 falls at 0.3, 17 follow a full stop and 32 a push (a backward push stalls it before mid-stance, it rolls back
  and lands behind), and 40 a restart from rest.
- **swing-leg retraction** (``retract``, off by default): once ahead of the stance foot the hip's damper acts on
  the swing foot's speed over the ground, so that it lands nearly at rest. It was on for the MuJoCo walkers while
  their slip rule counted the few milliseconds a soft impact takes to stop a landing foot as a slip; it also
  parks the swing foot early, which made the 0.25 gait's steps short (above).
- **heel assist**: when the push-off's onset torque from rest exceeds the ankle's limit (a long toe on a narrow
  stance) the front ankle presses its heel, which moves load off the rear foot and lowers the onset.
- **early lift-off** (``lift_reserve``, knee and torso walkers): the rear foot leaves once the front leg alone can
  vault its foot with ``lift_reserve`` J to spare, before rule 1's end; from a wide stance the swing leg otherwise
  has too far to go (rule_baselines.knee_thesis.KneePushOffLaw).
- **torso lean at the start** (``start_lean``, torso walker): where the ankles cannot start the walker (the onset
  beyond the ankle's limit: the torso walker weighs 20 kg against the knee walker's 15 kg, so a 30 N·m rear ankle
  puts the rear centre of pressure at its toe only in stances wider than the knee walker's), the torso leans
  forward by ``start_lean`` while standing and pushing off; that moves the centre of mass towards the front foot
  and the rear heel rises. Stances of half-angle 0.234–0.269 stood still for the whole episode without it. In a
  stance narrower than the toe the lean replaces the weight shift onto the front foot: with the knee walkers'
  0.10 m heel the centre of mass is behind the front heel there, and the weight shift rolled the walker backwards.
- **re-step** (``restep``, knee and torso walkers; None: off): standing where rule 1's onset would lift the front
  foot (half-angle up to 0.22), the walker first steps the front foot out to the half-angle ``restep`` (0.3), as a
  person steps into a wider stance before pushing off (rule_baselines.knee_thesis.KneeReStep): the rear ankle
  takes the weight (the rear toe is near the centre of mass in such a stance, where the front heel is 0.10 m
  ahead of it), the front knee lifts its foot, the hip carries it out and it comes down straight-kneed; from the
  wider stance rule 1 pushes off. The walker leans forward over the rear foot meanwhile (the centre of mass passes
  the rear toe by a few cm, the 2 kg foot's move outward adds 2 cm more), so it lands moving (0.3–0.5 rad/s) but
  with far too little energy to vault its new front foot: the landing is no heel strike to walk on from, and the
  push-off starts at once, from the moving walker. Started from rest at each half-angle 0.10–0.32 (seed 0, the
  report's restart table) the knee walker starts from 19 of the 23 stances, against 8 without (all of
  0.11–0.23 but 0.16; 0.24 and 0.25 still slip: there the onset does not lift the front foot and no re-step is
  taken, and re-stepping from them slipped too). Success on seeds 100–149 (``scripts/sweep_rule.py --envs
  biped_envs/KneeWalkerStart-v0 biped_envs/KneeWalkerRecover-v0 --first-seed 100 --settings "{'restep':
  None}" ...``): KneeWalkerStart 0.64 without, 0.82 / 0.84 / 0.86 / 0.82 / 0.68 at ``restep`` 0.28 / 0.29 / 0.3 /
  0.31 / 0.32; KneeWalkerRecover 0.10 → 0.14 (0.16 / 0.16 / 0.14 / 0.12 / 0.12); TorsoWalkerStart 0.78 → 0.90,
  TorsoWalkerRecover 0.62 → 0.70; KneeWalkerWalk and TorsoWalkerWalk stay 1.00. Confirmed on seeds 150–199:
  0.54 → 0.88, 0.10 → 0.28, 0.70 → 0.86, 0.70 → 0.76 (Walk 1.00); on the report's seeds 0–49: 0.60 → 0.84,
  0.16 → 0.24, 0.70 → 0.80, 0.62 → 0.78 (Walk 1.00). What is left:
  KneeWalkerStart's falls (seeds 100–199) are slips after the ordinary push-off from 0.22–0.27, the swing leg far
  behind at lift-off and the hip saturated; 26 of KneeWalkerRecover's 43 falls (seeds 100–149) follow a push with
  no full stop before, and 3 a re-step begun in the first control steps after a full stop, while the contacts
  still settle (the front foot bounces up, the swing stage's hip torque then slides it). Tried and dropped:
  stopping after the landing and restarting from rest (the walker rocks between its feet, each foot lifting in
  turn; 0.84 at 0.3 with an ankle damper of 100 N·m·s/rad to settle it), pushing with the rear ankle to the gait's
  energy while the front foot swings (it landed at 0.9 rad/s on a still-bent knee, which buckled: 8 of 23 stances),
  a hip torque that waits for the foot to clear the ground (the foot hardly moved while the walker fell
  forward: 13 of 23), a 0.05 or 0.1 s wait on both feet before lifting (KneeWalkerStart 0.84 / 0.84, Recover
  0.12 / 0.12), re-stepping from every stance narrower than 0.255 (0.78; with the foot coming down over 0.16 or
  0.25 rad rather than 0.08: 0.82 / 0.84; the 0.16 rad descent alone: 0.86), no hip torque until the front foot is
  off the ground (Start / Recover 0.86 / 0.18 on seeds 100–149 but 0.86 / 0.20 on 150–199, TorsoWalkerStart 0.84).
- **kick guard** (``kick_hip_limit``, N·m; by default 25 on the knee walker only, 1e3: no bound): while the swing foot
  is behind the stance foot and the swing knee flexes faster than 3 rad/s, the hip torque is held within
  ``kick_hip_limit`` (rule_baselines.knee_thesis.KneeKickGuard). At the end of a push-off from a stance of 0.22–0.31 the
  rear heel is up 0.38–0.40 rad; once the foot is off the ground the walker's levelling servo snaps it level in some 30
  ms, and its reaction on the shank, which the knee gait's level-foot swing-leg model does not have, kicks the knee to
  15 rad/s, which the knee servo then brakes; meanwhile the front contact, which took the whole weight at once,
  rebounds. 30–40 ms after lift-off the stance foot carries 55–60 N of the 147 N weight (the knee model: 92–120 N) while
  the saturated hip's reaction and the stance ankle's push load it with 34–48 N: it slips, or hops off the ground and
  lands by luck (KneeWalkerStart seeds 148 and 105, the same stance 0.269, per-step traces of the contact forces). Of
  the 7 falls of KneeWalkerStart on seeds 100–149, 6 are such lift-off slips (5 after the ordinary push-off from
  0.256–0.273, 1 after a re-step's push-off, seed 103), 1 a re-step begun after the walker had already fallen back (seed
  135); on 150–199, of 6 falls, 2 are lift-off slips and 4 follow the contacts' settling in the first 30–80 ms (the
  front foot bounces, the rear leg is labelled stance for a step), which the guard does not touch. Success
  (``scripts/sweep_rule.py --envs biped_envs/KneeWalkerStart-v0 ... --first-seed 100 --settings "{}" "{'kick_hip_limit':
  1e3}"``): KneeWalkerStart 0.86 → 0.94 on seeds 100–149 (0.86 / 0.94 / 0.96 at 15 / 20 / 25 N·m with the bound applied
  after the stance ankle's, 0.90 / 0.86 with a knee-rate gate of 1.5 / 5 rad/s at 20 N·m), 0.88 either way on 150–199
  (two lift-off slips fixed, two others at 0.28 and 0.31 made), on the report's seeds 0–49, checked once at the end,
  0.84 → 0.88; KneeWalkerRecover 0.40 either way, 0.30 → 0.40, 0.34 → 0.46; KneeWalkerWalk 1.00. From rest at each
  half-angle 0.10–0.32 (seed 0, the report's restart table) it starts from 22 of 23 stances, against 19 (0.16, 0.24,
  0.25 fixed; 0.10 still slips). Not on the torso walker: TorsoWalkerStart 0.74 either way on seeds 100–149, 0.86 → 0.88
  on 150–199, TorsoWalkerRecover 0.60 → 0.60 (100–149), but its restart table 21 → 19 of 23 (0.12 fixed; 0.18, 0.28,
  0.29 slip 7 control steps after lift-off, once the guard has let go, the hip saturated again while its foot is still
  unloaded). Tried and dropped: a swing-knee target of 0.7 / 0.9 rad while the foot is behind (it fixed the 5 lift-off
  slips but made others: 0.82 / 0.80), no stance-ankle push during the kick (0.62: the push is needed).
- **roll-back with the ankle's work** (``rollback_ankle_work``, knee walker; 0: off): rule 2 decides that the
  walker rolls back (and sends the swing foot behind) only if its energy plus ``rollback_ankle_work`` times the
  work the stance ankle can still do before mid-stance — its torque at the foot's ZMP limit (the hip idle) times
  the stance leg's remaining angle — is short of vaulting the stance foot. Without it the test reads the energy
  alone, and a slow landing of the knee walker (half-angle 0.24–0.37 at 0.6–0.8 rad/s, after a push or a long
  step) is judged a roll-back from the first control step after the impact, while the stance leg still turns
  forward and the vault push is about to put 12 N·m (the ZMP limit, 0.08 m of heel under 147 N) into it over
  0.2–0.3 rad, 2.5–3.5 J, about the shortfall: the hip holds the swing leg behind, its weight behind the hip keeps
  the centre of mass back, the stance leg stalls and the walker rolls back onto a swing foot whose knee is still
  flexed for clearance, which buckles or slips. Of KneeWalkerRecover's 34 falls on seeds 100–149 without it
  (per-step traces of the rule), 20 end such a roll-back held from the step's heel strike (13 after a push, 6
  after a plain step, 1 after a restart); with it 26 falls, 5 of them sustained roll-backs. Success
  (``scripts/sweep_rule.py --envs biped_envs/KneeWalkerRecover-v0 --first-seed 100 --settings
  "{'rollback_ankle_work': 0}" "{}" ...``): KneeWalkerRecover 0.32 / 0.36 / 0.42 / 0.48 / 0.46 / 0.46 / 0.46 at
  0 / 0.5 / 0.75 / 1 / 1.25 / 1.5 / 2 on seeds 100–149, 0.30 → 0.38 on 150–199; KneeWalkerStart 0.86 → 0.88
  and 0.88 either way, KneeWalkerWalk 1.00 on both; on the report's seeds 0–49, checked once at the end,
  Recover 0.34 → 0.44, Start 0.84 → 0.86, Walk 1.00. Not on the torso walker: TorsoWalkerRecover 0.70 → 0.72 on
  100–149 but 0.76 → 0.72 on 150–199 (0.68 / 0.74 at 0.5 / 1.5 on 100–149, 0.74 at 1.5 on 150–199; Start 0.90
  either way), no gain shown; nor on the footed and analytic walkers (FootedWalkerRecover 0.90 on 100–149).
  What is left (26 falls on 100–149): 13 after a backward push, 6 after a forward one, 7 restarts after
  a full stop (2 of them re-steps). 7 are slips at a short landing (half-angle about 0.22 at 0.5–0.75 rad/s,
  6 after a backward push); in seed 107 the new stance leg turns slower than ``heel_strike_rate``, the trailing
  heel is up, and rule 1 pushes off with the trailing ankle (−22 N·m) on the moving walker, sliding that foot.
  Tried and dropped: reading both feet down and moving (forward) within the 40 ms after the legs swapped as a
  heel strike in progress (0.48 → 0.44 on 100–149: 2 such seeds saved, 5 others lost).
"""

from __future__ import annotations

import numpy as np

from biped_envs.models.params import check_range
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE
from rule_baselines.base import OBS_DTH_ST, OBS_DTH_SW, OBS_TH_ST, OBS_TH_SW, OBS_TORSO, RulePolicy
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


#: Torso walkers in a stance narrower than the toe push off once the torso has leaned this fraction of ``start_lean``.
LEAN_READY = 0.8


class ThesisPolicy(RulePolicy):
    name = "thesis"

    def __init__(self, env, step_angle: float | None = None, hip_stiffness: float = 150.0, hip_damping: float = 15.0,
                 energy_gain: float = 20.0, target_energy: float | None = None, ankle_rate: float = 1.0,
                 rate_gain: float = 40.0, friction_margin: float = 0.9, zmp_margin: float = 0.8,
                 vault_reserve: float = 2.0, rest_rate: float = 0.05,
                 heel_strike_rate: float = 0.75, retract: bool = False, soft_impacts: bool | None = None,
                 impact_settle_time: float | None = None, stop_unvaultable: bool | None = None,
                 lift_reserve: float | None = 1.0, start_lean: float = 0.3, vault_gain: float | None = None,
                 restep: float | None = 0.3, kick_hip_limit: float | None = None,
                 rollback_ankle_work: float | None = None) -> None:
        super().__init__(env)
        self.view = (ModelView(self.params) if self.limbs is None
                     else KneeModelView(self.params, env.unwrapped.walker_params, self.limbs))
        # Knee walkers (self.limbs set) push off keeping the front foot loaded, and lift the rear foot once the
        # front leg can vault with ``lift_reserve`` J to spare (rule_baselines.knee_thesis.KneePushOffLaw).
        if self.limbs is not None:
            self.push = KneePushOffLaw(self.view, ankle_rate, rate_gain, friction_margin, lift_reserve=lift_reserve)
        else:
            self.push = PushOffLaw(self.view, ankle_rate, rate_gain, friction_margin)
        if soft_impacts is None:  # MuJoCo's impacts take milliseconds; the analytic ones are instantaneous
            soft_impacts = getattr(env.unwrapped, "walker", None) is not None
        self.soft_impacts = bool(soft_impacts)
        if step_angle is None:  # a longer step on MuJoCo: its full stops then leave a stance wider than the toe
            step_angle = 0.3 if self.soft_impacts else 0.25
        if stop_unvaultable is None:  # a soft impact gives the new stance leg its rate over milliseconds
            stop_unvaultable = not self.soft_impacts
        self.stop_unvaultable = bool(stop_unvaultable)
        self.swing = SwingLaw(step_angle, hip_stiffness, hip_damping, retract)
        if impact_settle_time is None:
            impact_settle_time = 0.04 if self.soft_impacts else 0.0
        settle = check_range("impact_settle_time", impact_settle_time, 0.0, 1.0)
        self.settle_steps = int(round(settle / env.unwrapped.dt))
        # Only a rule that settles needs to remember the last heel strike.
        self.memory_size = 3 if self.settle_steps else 0
        # Two extensions are on by default only for the knee walker (no torso): on the torso walker they showed no
        # gain (module docstring, kick guard and roll-back with the ankle's work).
        knee_walker = self.limbs is not None and not self.view.body.has_torso
        # Knee walkers in a stance too narrow for rule 1 step the front foot out first (KneeReStep); the stage of
        # that manoeuvre joins the memory.
        self.restep = None
        if restep is not None:
            check_range("restep", restep, 0.0, 0.6, low_open=True)
        if restep is not None and self.limbs is not None:
            self.restep = KneeReStep(self.view, self.limbs, self.swing, self.push, restep, zmp_margin,
                                     friction_margin)
            self.memory_size = 4
        # The knee walker bounds the hip while the swing knee is kicked into flexion after a foot leaves
        # (KneeKickGuard).
        if kick_hip_limit is None:
            kick_hip_limit = 25.0 if knee_walker else None
        self.kick_guard = None
        if kick_hip_limit is not None:
            kick_guard = KneeKickGuard(kick_hip_limit)
            if self.limbs is not None:  # straight legs have no knee to kick
                self.kick_guard = kick_guard
        self.start_lean = check_range("start_lean", start_lean, 0.0, 0.8)
        self.energy_gain = check_range("energy_gain", energy_gain, 0.0, 1e4)
        self.zmp_margin = check_range("zmp_margin", zmp_margin, 0.0, 1.0, low_open=True)
        self.vault_reserve = check_range("vault_reserve", vault_reserve, -1e6, 1e6)
        self.rest_rate = check_range("rest_rate", rest_rate, 0.0, 1e3)
        self.heel_strike_rate = check_range("heel_strike_rate", heel_strike_rate, 0.0, 1e3)
        if vault_gain is None:  # the energy regulation's gain, on soft impacts (module docstring, vault push)
            vault_gain = self.energy_gain if self.soft_impacts else 0.0
        self.vault_gain = check_range("vault_gain", vault_gain, 0.0, 1e4)
        if rollback_ankle_work is None:  # the knee walker only (module docstring, roll-back with the ankle's work)
            rollback_ankle_work = 1.0 if knee_walker else 0.0
        self.rollback_ankle_work = check_range("rollback_ankle_work", rollback_ankle_work, 0.0, 10.0)
        if target_energy is None:
            target_energy = self._energy_of(THESIS_VIRTUAL_SLOPE_STATE)
        self.target_energy = check_range("target_energy", target_energy, 0.0, 1e6)

    def _energy_of(self, gait_state) -> float:
        obs = np.zeros(8)
        obs[[OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW]] = gait_state
        self.view.load(obs)
        return self.view.energy()

    def swing_target(self, obs: np.ndarray) -> float:
        """Rule 2 puts the swing foot where the walker is falling: ahead, unless it cannot vault its stance foot
        any more and rolls back — then behind, so that it lands on both feet and restarts (our extension)."""
        short = self.view.energy() + self.ankle_vault_work(obs) < self.view.vault_energy()
        rolling_back = obs[OBS_TH_ST] < 0.0 and short
        return self.swing.step_angle if rolling_back else -self.swing.step_angle

    def ankle_vault_work(self, obs: np.ndarray) -> float:
        """Before mid-stance: ``rollback_ankle_work`` times the work the stance ankle can still do on the way to the
        vertical, pushing at the foot's ZMP limit (the hip idle) over the stance leg's remaining angle."""
        if self.rollback_ankle_work == 0.0 or obs[OBS_TH_ST] >= 0.0:
            return 0.0
        push = ankle_torque_inside_foot(self.view, 0.0, 1e6, self.zmp_margin)
        return self.rollback_ankle_work * max(push, 0.0) * -obs[OBS_TH_ST]

    def vault_push(self, obs: np.ndarray, wanted: float) -> float:
        """Single support before mid-stance: while the stance leg alone could not vault its foot
        (``stance_vault_margin`` < 0), the stance ankle pushes by ``vault_gain`` times the shortfall (J), or by what
        the energy regulation wants if that is more (module docstring, vault push)."""
        if self.vault_gain == 0.0 or obs[OBS_TH_ST] >= 0.0:
            return wanted
        shortfall = -self.view.stance_vault_margin()
        return max(wanted, self.vault_gain * shortfall) if shortfall > 0.0 else wanted

    def heel_strike_in_progress(self, obs: np.ndarray, phase: str) -> bool:
        """Both feet down, but the walker is not standing or pushing off: its feet flat while the legs move
        (``rest_rate``), or the front leg turning faster than a push-off from rest makes it (``heel_strike_rate``;
        the analytic push-offs of the Start task reach 0.64 rad/s, its post-impact rates are 0.82 rad/s and more).
        A landing after which the stance leg cannot vault its foot is a stop, not a step."""
        if self.stop_unvaultable and self.view.stance_vault_margin() < 0.0:
            return False
        if phase == REST and self.legs_moving(obs):
            return True
        return obs[OBS_DTH_ST] > self.heel_strike_rate

    def legs_moving(self, obs: np.ndarray) -> bool:
        """The legs turn faster than ``rest_rate`` (rad/s, the two rates' magnitudes summed)."""
        return abs(obs[OBS_DTH_ST]) + abs(obs[OBS_DTH_SW]) > self.rest_rate

    def swing_hip_torque(self, obs: np.ndarray) -> float:
        return self.swing.torque(obs, self.swing_target(obs))

    def trailing_foot_leaves(self, obs: np.ndarray) -> bool:
        """Knee walkers: the trailing foot leaves where the straight-legged rule walks on or lifts its toe."""
        phase = self.view.load(obs)
        return phase != SINGLE and (self.heel_strike_in_progress(obs, phase) or self.push.finished(obs))

    def ankles_cannot_start(self) -> bool:
        """Standing: the push-off's onset torque (from the loaded view) is beyond the rear ankle's limit."""
        return -1.05 * self.view.push_off_onset_torque() > self.torque_limits[2]

    def torso_lean(self, obs: np.ndarray) -> float:
        """Torso walkers: lean the torso forward by ``start_lean`` while standing where the ankles cannot start the
        walker or the push-off's onset would lift the front foot (a stance narrower than the toe), and keep it
        leaned (once the observed pitch is past half of it) until the push-off ends. The lean moves the centre of
        mass towards the front foot, which takes load off the rear foot and lowers the onset torque; the lumped
        model the rule reads has the torso in the hip and cannot see it, so the lean is judged by its effect: the
        heel rises."""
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
        """A torso walker (its observation has the torso's pitch) with a start lean."""
        return self.start_lean > 0.0 and len(obs) > OBS_TORSO

    def initial_memory(self) -> np.ndarray:
        # (θ_st and θ_sw at the last control step, control steps since the last heel strike[, re-step stage])
        memory = [0.0, 0.0, float(self.settle_steps)]
        return np.array(memory + [IDLE] if self.restep is not None else memory)

    def wants_restep(self, obs: np.ndarray) -> bool:
        """Standing at rest (flat feet, legs still) where rule 1's onset would lift the front foot."""
        phase = self.view.load(obs)
        if phase != REST or self.legs_moving(obs):
            return False
        return self.push.lifts_front_foot()

    def limb_torques(self, obs: np.ndarray, leg_torques: np.ndarray, extra: int, memory) -> np.ndarray:
        if self.restep is None or memory is None or memory[3] == IDLE:
            return super().limb_torques(obs, leg_torques, extra, memory)
        return self.restep.limb_torques(obs, leg_torques, memory[3], extra)

    def torques_with_memory(self, obs: np.ndarray, memory: np.ndarray) -> np.ndarray:
        theta_st, theta_sw = obs[OBS_TH_ST], obs[OBS_TH_SW]
        # The legs swapped at a heel strike: each angle is now nearer to what the other leg's was. (Legs passing
        # each other keep their own angles: a swing leg retreating past a walker that rolls back is no strike.)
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

    def torques(self, obs: np.ndarray) -> np.ndarray:
        phase = self.view.load(obs)
        if phase != SINGLE and self.heel_strike_in_progress(obs, phase):
            # The analytic heel strike lifts the trailing foot at once; MuJoCo's contacts take a few milliseconds
            # to, and a foot can roll onto its toe meanwhile. Walk on as in single support: on soft impacts
            # leaving the trailing foot to the impact, else lifting its toe.
            if self.soft_impacts:
                return np.zeros(3)
            hip = hip_torque_inside_cone(self.view, self.swing_hip_torque(obs), 0.0, self.push.friction_margin)
            lift = toe_lift_torque(self.view, hip, 0.0) if phase == PUSH_OFF else 0.0
            return np.array([hip, 0.0, lift])
        if phase == SINGLE:
            wanted = self.energy_gain * (self.target_energy - self.view.energy())
            if wanted < 0.0 and obs[OBS_TH_ST] < 0.0 and self.view.stance_vault_margin() < self.vault_reserve:
                wanted = 0.0  # braking before mid-stance would stall the vault: the surplus is in the swing leg
            wanted = self.vault_push(obs, wanted)
            hip = hip_torque_inside_cone(self.view, self.swing_hip_torque(obs), 0.0, self.push.friction_margin)
            if self.kick_guard is not None:
                hip = self.kick_guard.hip_torque(obs, hip)
            ankle = ankle_torque_inside_foot(self.view, hip, wanted, self.zmp_margin)
            return np.array([hip, ankle, 0.0])
        if self.push.finished(obs):  # the toe lifts in this step: from now on the front foot carries everything
            hip = hip_torque_inside_cone(self.view, self.swing_hip_torque(obs), 0.0, self.push.friction_margin)
            lift = toe_lift_torque(self.view, hip, 0.0) if phase == PUSH_OFF else 0.0
            return np.array([hip, 0.0, lift])
        if phase == REST and self.push.lifts_front_foot():
            if not self.can_lean(obs):
                return np.array([0.0, weight_shift_torque(self.view), 0.0])
            if obs[OBS_TORSO] < LEAN_READY * self.start_lean:
                # A torso walker leans instead (torso_lean): the weight shift would need the centre of mass over the
                # front foot, and a knee walker's is behind its heel; the lean brings it past the rear toe.
                return np.zeros(3)
        front = 0.0
        if phase == REST and self.ankles_cannot_start():
            # The onset is beyond the ankle's limit (a long toe on a narrow stance): the front ankle presses its
            # heel and takes load off the rear foot, which lowers the onset (our extension of rule 1).
            front = min(self.view.heel_assist_torque(self.zmp_margin), self.torque_limits[1])
        return np.array([0.0, front, self.push.rear_ankle_torque(obs, phase, stance_ankle=front)])

