"""Issue 17 item 3: which reading of the thesis' ZMP (eq. 4.7) gives its printed −8.7 … 8.9 cm at 4°?"""

from __future__ import annotations

import itertools
import math

import numpy as np

from biped_envs import analysis
from biped_envs.reproduce.page import fmt


def zmp_readings(fast: bool) -> str:
    """Search the family Z = (±τ_i ± τ_j ± g sin θ_k M) / D on the 4° gait (Asano's field) for the printed range:
    τ from {stance ankle, hip, ankle − hip, none}, θ_k the stance or swing angle (or none), M from the printed
    mH L + m a and its neighbours, D from (mH + m) g, (mH + 2m) g and the normal force."""
    from biped_envs.reproduce.active import PRINTED_ZMP_4DEG, eq_4_7, level_env, virtual_gravity_gait
    from biped_envs.reproduce.trajectory import record

    env = level_env()
    params = env.unwrapped.params
    fixed, law = virtual_gravity_gait(env, math.radians(4.0), "asano", 0.002 if fast else 0.0005)
    traj = record(params, analysis.section_to_state(fixed.point), law, dt=0.002 if fast else 0.0005)
    g, mh, m, L, a = params.gravity, params.hip_mass, params.leg_mass, params.leg_length, params.leg_com
    torques = {"τ_a": traj.ankle, "τ_h": traj.hip, "(τ_a − τ_h)": traj.ankle - traj.hip, "": 0 * traj.ankle}
    angles = {"sin θ_st": np.sin(traj.states[:, 0]), "sin θ_sw": np.sin(traj.states[:, 1])}
    masses = {"(mH L + m a)": mh * L + m * a, "(mH L + m a + m L)": mh * L + m * a + m * L, "m b": m * (L - a)}
    denominators = {"(mH + m) g": (mh + m) * g, "(mH + 2m) g": (mh + 2 * m) * g, "N": traj.normal}
    low, high = PRINTED_ZMP_4DEG
    found = []
    for (n1, t1), (n2, t2) in itertools.combinations(torques.items(), 2):
        for s1, s2, sg in itertools.product((1, -1), repeat=3):
            for (na, av), (nm, mv), (nd, dv) in itertools.product(angles.items(), masses.items(),
                                                                  denominators.items()):
                z = (s1 * t1 + s2 * t2 + sg * g * av * mv) / dv
                misfit = abs(z.min() - low) + abs(z.max() - high)
                terms = " ".join(f"{'+' if s > 0 else '−'} {n}" for s, n in ((s1, n1), (s2, n2)) if n)
                found.append((misfit, f"({terms} {'+' if sg > 0 else '−'} g {na} {nm}) / {nd}", z.min(), z.max()))
    found.sort(key=lambda f: f[0])
    cop, z47 = traj.zmp, eq_4_7(traj, params)
    best = "; ".join(f"`{f}` gives {100 * lo:.1f} … {100 * hi:.1f} cm" for _, f, lo, hi in found[:3])
    return ("**3. The ZMP range at 4° (−8.7 … 8.9 cm).** On the 4° gait that reproduces the printed initial "
            f"condition (Asano's field), the centre of pressure −τ_ankle / N spans {100 * cop.min():.1f} … "
            f"{100 * cop.max():.1f} cm and eq. 4.7 as printed {100 * z47.min():.1f} … {100 * z47.max():.1f} cm. A "
            f"search over {len(found)} readings of eq. 4.7 (signs of the torques and of the gravity term, stance or "
            "swing angle, three mass moments, three denominators) finds none within a centimetre of both printed "
            f"ends: the best three are {best} (misfits {', '.join(fmt(100 * f[0], 1) for f in found[:3])} cm). The "
            "printed range is not reproduced; the thesis' own torque equations for the virtual slope (ch. 3.6, "
            "'Torques are calculated from the equations') are missing from the text, and with them whatever "
            "produced the plot.")
