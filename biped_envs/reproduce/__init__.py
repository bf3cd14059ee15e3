"""The thesis, figure by figure: ``python -m biped_envs.reproduce [--fast] [--out DIR]`` writes a PNG per figure
and one Markdown page (``docs/thesis/README.md``) with each result beside the thesis' printed claim and a verdict.

The reproduction sits above every other layer: it runs the analytic models, the MuJoCo walkers, the rules of
``rule_baselines`` and the trained agents of ``trained_agents/``. ``--fast`` (coarse grids, few steps) is what the
test suite runs (tests/test_reproduce.py); :func:`build` returns the page's sections with the key numbers.
"""

from __future__ import annotations

import time
from pathlib import Path

from biped_envs.reproduce.page import Section, render

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "docs" / "thesis"


def build(out: Path, fast: bool) -> list[Section]:
    """Compute every section, writing its figures into ``out``."""
    from biped_envs.reproduce import active, four_bar, friction, mujoco_twin, passive, rimless, step_maps

    plan = [
        ("Passive walking down a slope (ch. 3.5, Fig. 3.6)", passive.fig_3_6),
        ("Rimless wheel (ch. 3.1–3.2)", rimless.rimless_wheel),
        ("Virtual slope (ch. 3.6, 4.2.1, Figs. 4.5a/b)", active.virtual_slope),
        ("Springs and dampers (ch. 3.7, 4.2.2, Figs. 3.9, 3.10, 4.6)", active.spring_damper),
        ("Friction and the start from rest (ch. 5)", friction.friction),
        ("Four-bar push-off (ch. 6.5, Figs. 6.5–6.9)", four_bar.four_bar_section),
        ("The MuJoCo twin of the passive walker", mujoco_twin.mujoco_twin_section),
        ("The claims not reproduced before: what we found", step_maps.investigations),
        ("Beyond the thesis: bifurcation of the passive walker", passive.bifurcation),
        ("Beyond the thesis: basins of attraction and closed-loop step maps", step_maps.step_maps),
    ]
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    for title, make in plan:
        section = Section(title)
        started = time.time()
        make(section, out, fast)
        section.numbers["seconds"] = time.time() - started
        sections.append(section)
    return sections


def write(out: Path, fast: bool, command: str) -> list[Section]:
    started = time.time()
    sections = build(out, fast)
    (out / "README.md").write_text(render(sections, time.time() - started, command))
    return sections
