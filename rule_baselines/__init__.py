"""The thesis' walking rules as scripted policies with stable-baselines3's ``predict`` interface.

    import gymnasium as gym, numpy as np, biped_envs, rule_baselines
    env = gym.make("biped_envs/FootedWalkerStart-v0")
    policy = rule_baselines.make("thesis", env)
    obs, _ = env.reset(seed=0)
    state, start = None, np.array([True])
    action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)

A rule may remember what it saw (``thesis`` on the MuJoCo walkers counts the control steps since the last heel
strike): like a recurrent SB3 policy it returns its memory as ``state``, to be passed back with the next
observation, and forgets it where ``episode_start`` is True; called without its state after an episode's first
step it raises a ValueError (``rule_baselines.base``).

``thesis`` is ch. 7.1.1's rule plus named extensions for walkers the thesis does not model, each on by default
where ``rule_baselines.thesis.EXTENSIONS`` says: ``make("thesis", env, extensions=())`` is the rule as printed,
``extensions={"kick_guard": False}`` switches one off (docs/rules/thesis_extensions.md).

| name | rule | meant for |
| --- | --- | --- |
| ``passive`` | zero torque (ch. 3.5) | ``Passive`` |
| ``virtual_gravity`` | level ground as a virtual slope φ (ch. 3.6) | ``Walk`` |
| ``spring_damper`` | springs and dampers at hip and ankle (ch. 3.7) | ``Walk`` |
| ``ankle_push_off`` | rule 1: push off from rest at a constant ankle velocity (ch. 7.1.1) | ``Start`` |
| ``swing_leg_forward`` | rule 2: swing leg forward, stance-ankle damper (ch. 7.1.1) | ``Start`` |
| ``thesis`` | guidelines + rules 1 and 2 as one state machine (ch. 7.1.1) | ``Start``, ``Walk``, ``Recover`` |
"""

from __future__ import annotations

from rule_baselines.base import RulePolicy
from rule_baselines.passive import PassivePolicy
from rule_baselines.push_off import AnklePushOffPolicy, SwingLegForwardPolicy
from rule_baselines.spring_damper import SpringDamperPolicy
from rule_baselines.thesis import ThesisPolicy
from rule_baselines.virtual_gravity import VirtualGravityPolicy

RULES: dict[str, type[RulePolicy]] = {
    cls.name: cls
    for cls in (PassivePolicy, VirtualGravityPolicy, SpringDamperPolicy, AnklePushOffPolicy,
                SwingLegForwardPolicy, ThesisPolicy)
}


def make(name: str, env, **params) -> RulePolicy:
    """Build the rule ``name`` for ``env`` with its parameters (validated: ValueError naming a bad one)."""
    if name not in RULES:
        raise ValueError(f"rule must be one of {sorted(RULES)}, got {name!r}")
    return RULES[name](env, **params)


__all__ = ["RULES", "RulePolicy", "make"]
