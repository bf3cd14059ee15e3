"""``python -m biped_envs.reproduce --fast``: the page is written and its key numbers are the closed forms'."""

import math

import numpy as np
import pytest

from biped_envs.reproduce import write
from biped_envs.reproduce.page import REPRODUCED, THESIS_ERROR


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("thesis")
    sections = write(out, fast=True, command="python -m biped_envs.reproduce --fast")
    return out, {s.title.split(" (")[0]: s for s in sections}


def numbers(page, prefix):
    return next(s for title, s in page[1].items() if title.startswith(prefix)).numbers


def test_the_page_and_a_png_per_figure_are_written(page):
    out, _ = page
    text = (out / "README.md").read_text()
    assert "| where | claim | printed | ours | difference | verdict | reason |" in text
    for png in ("fig_3_6_passive_step.png", "rimless_wheel.png", "fig_4_5a_virtual_slope_step.png",
                "fig_4_5b_virtual_slope_range.png", "fig_3_9_spring_damper.png", "fig_4_6b_spring_damper_surface.png",
                "friction_start.png", "fig_6_5_four_bar.png", "bifurcation_passive.png", "basins.png"):
        assert (out / png).stat().st_size > 10_000, png
        assert f"({png})" in text


def test_passive_limit_cycle_energy_and_convergence(page):
    n = numbers(page, "Passive")
    assert (n["fixed_theta"], n["fixed_rate_st"], n["fixed_rate_sw"]) == pytest.approx(
        (-0.271029, 1.092384, 0.377374), abs=1e-6)  # docs/physics_numbers.md
    assert n["energy_drift"] < 1e-8
    assert n["convergence_error"] < 1e-3
    # The legs cross before mid-stance; the potential energy peaks well after that.
    assert n["pe_peak_time"] > n["crossing_time"] + 0.05


def test_rimless_wheel_closed_forms_match_the_simulation(page):
    n = numbers(page, "Rimless")
    assert n["rimless_min_rate_error"] < 1e-3  # 14 bisections of [0, 3] rad/s: 2e-4
    assert n["rimless_steady_error"] < 1e-9
    assert n["rimless_fixed_point_step_error"] < 1e-9


def test_asanos_virtual_slope_gives_the_printed_digits_and_its_cost_of_transport(page):
    n = numbers(page, "Virtual")
    assert (round(n["asano_theta"], 4), round(n["asano_rate_st"], 4), round(n["asano_rate_sw"], 4)) == (
        -0.2989, 1.1413, 0.2167)
    assert round(n["slope_rate_st"], 4) == 1.1399
    assert -0.09 < n["cop_min_4"] < n["cop_max_4"] < 0.0  # behind the ankle throughout
    assert n["cot_4"] == pytest.approx(math.tan(math.radians(4.0)), rel=0.05)


def test_friction_numbers(page):
    n = numbers(page, "Friction")
    weight, r = 20 * 9.81, 0.15
    assert n["toe_torque_02"] == pytest.approx(r * weight / 2 / (1 - r / (2 * math.sin(0.2))), rel=1e-9)
    assert n["eq_5_1_02"] == pytest.approx(0.098, abs=5e-4)
    assert n["toe_torque_02"] < n["slip_steel_02"] < n["slip_rubber_02"]


def test_four_bar_agrees_with_mujoco(page):
    n = numbers(page, "Four-bar")
    assert n["four_bar_angle_deg"] < 2.0
    assert n["four_bar_phase_fraction"] >= 0.98


def test_step_maps_of_the_passive_walker_and_the_controllers(page):
    """(The basin itself is tested in tests/test_basin.py; the fast grid is too coarse for the passive one.)"""
    n = numbers(page, "Beyond the thesis: basins")
    # The rule replaces the slope and nothing else: its step map is the passive 4° gait's (docs/physics_numbers.md).
    assert n["virtual_gravity_spectral_radius"] == pytest.approx(0.5609, abs=2e-3)
    assert n["passive_spectral_radius"] == pytest.approx(0.5800, abs=1e-4)
    for k in ("passive", "thesis", "virtual_gravity", "ppo_walk_seed0"):
        assert n[f"{k}_residual"] < 1e-9 and n[f"{k}_eig_step_change"] < 1e-2
        assert n[f"{k}_spectral_radius"] < 1.0
    assert 0.0 < n["ppo_walk_seed0_basin_fraction"] < 1.0
    # The thesis rule corrects the energy: it holds more of the grid and stands larger backward pushes than the
    # virtual slope, which only inherits the passive gait.
    assert n["thesis_basin_fraction"] > n["virtual_gravity_basin_fraction"]
    assert n["thesis_push_backward"] > n["virtual_gravity_push_backward"]


def test_every_claim_has_a_verdict_and_the_known_thesis_errors_are_called_so(page):
    out, sections = page
    claims = [c for s in sections.values() for c in s.claims]
    assert {c.verdict for c in claims} <= {REPRODUCED, "close", "not reproduced", THESIS_ERROR}
    errors = " ".join(c.where for c in claims if c.verdict == THESIS_ERROR)
    for where in ("eq. 3.2", "eq. 3.9", "eq. 5.1", "5.1.3"):
        assert where in errors
    assert np.isfinite([s.numbers["seconds"] for s in sections.values()]).all()
