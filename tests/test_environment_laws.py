"""The environment's laws: each friction law's torque is written once and evaluated the same
by CasADi and NumPy, the gravity laws come from their registry, and the registries import
neither CasADi nor NumPy (the command line's flags are made from them)."""

import math
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from curvedswim.dynamics.environment import (
    FRICTION_LAWS,
    GRAVITY_LAWS,
    Coulomb,
    EnvironmentSettingError,
    GravityWell,
    SmoothCoulomb,
    Tabulated,
    Viscous,
)
from curvedswim.viz.scene_words import describe_environment

SPEEDS = np.array([-0.3, -0.02, -1e-4, 0.0, 3e-5, 0.01, 0.2, 5.0])  # rad/s

HAND_WRITTEN = {  # the laws' torques written again here, kg m^2/s^2
    "smooth": (SmoothCoulomb(2e-3, 0.03), lambda w: -2e-3 * (2 / math.pi) * math.atan(w / 0.03)),
    "coulomb": (Coulomb(2e-3), lambda w: -2e-3 * (w > 0) + 2e-3 * (w < 0)),
    "viscous": (Viscous(0.5), lambda w: -0.5 * w),
}


@pytest.mark.parametrize("name", HAND_WRITTEN)
def test_each_law_evaluates_its_one_formula_alike_in_casadi_and_numpy(name):
    law, torque = HAND_WRITTEN[name]
    assert FRICTION_LAWS[name] is type(law)
    expected = np.array([torque(w) for w in SPEEDS])
    assert law.numpy(SPEEDS) == pytest.approx(expected, rel=1e-15, abs=0)
    assert np.asarray(law.torque(ca.DM(SPEEDS))).ravel() == pytest.approx(expected, rel=1e-15)
    assert law.numpy(SPEEDS.reshape(2, 4)).shape == (2, 4)
    assert [float(law.torque(w)) for w in SPEEDS] == pytest.approx(expected, rel=1e-15)


def test_sums_and_tables_share_the_formula():
    table = Tabulated((-1.0, 0.0, 2.0), (1e-3, 0.0, -4e-3))
    by_hand = np.array([3e-4, 2e-5, 1e-7, 0.0, -6e-8, -2e-5, -4e-4, -4e-3])  # 5 rad/s: the end held
    assert table.numpy(SPEEDS) == pytest.approx(by_hand, rel=1e-12)
    assert np.asarray(table.torque(ca.DM(SPEEDS))).ravel() == pytest.approx(by_hand, rel=1e-12)
    total = SmoothCoulomb(2e-3, 0.03) + Viscous(0.5) + table
    sum_by_hand = HAND_WRITTEN["smooth"][0].numpy(SPEEDS) - 0.5 * SPEEDS + by_hand
    assert total.numpy(SPEEDS) == pytest.approx(sum_by_hand, rel=1e-12)
    assert (SmoothCoulomb(1e-3) + Coulomb(2e-3)).split()[0] == 2e-3


def test_the_none_law_builds_no_friction_and_unknown_laws_are_refused():
    assert FRICTION_LAWS["none"].from_values({}) is None
    assert list(FRICTION_LAWS) == ["smooth", "coulomb", "viscous", "none"]
    with pytest.raises(EnvironmentSettingError, match="smooth, coulomb, viscous, none, not 'dry'"):
        FRICTION_LAWS["dry"]
    with pytest.raises(EnvironmentSettingError, match="small_angle, full, layout, not 'flat'"):
        GravityWell(1e-4, 1.0, 1.0, law="flat")


@pytest.mark.parametrize("law", ["small_angle", "full", "layout"])
def test_each_gravity_law_evaluates_alike_in_casadi_and_numpy(law):
    well = GravityWell(0.3, total_mass=0.8, radius=0.5, law=law, phi_well=0.2)
    phi = np.array([-1.0, 0.0, 0.4, 2.0])
    tau_g, g_sin = 0.8 * 9.81 * 0.5 * math.sin(0.3), 9.81 * math.sin(0.3)
    moment = (0.4, -0.1)  # kg m
    expected = {
        "small_angle": -tau_g * (phi - 0.2),
        "full": -tau_g * np.sin(phi - 0.2),
        "layout": -g_sin * (np.sin(phi - 0.2) * 0.4 - np.cos(phi - 0.2) * 0.1),
    }[law]
    assert well.numpy(phi, moment) == pytest.approx(expected, rel=1e-14)
    assert [float(well.torque(p, moment)) for p in phi] == pytest.approx(expected, rel=1e-14)
    assert well.needs_mass_moment == (law == "layout")


def test_the_figure_names_each_gravity_law():
    words = {
        law: describe_environment(type("E", (), {"friction": None,
                                                 "potential": GravityWell(1e-4, 1, 1, law)}))
        for law in GRAVITY_LAWS
    }
    assert "full sine law" in words["full"] and "full sine" not in words["layout"]
    assert "mass moment" in words["layout"] and words["small_angle"].endswith("(gravity well)")


def test_the_registries_import_neither_casadi_nor_numpy():
    code = ("import sys\nfrom curvedswim.dynamics.environment import FRICTION_LAWS\n"
            "from curvedswim.scenario import Scenario\nScenario()\n"
            "print(sorted(m for m in ('casadi', 'numpy') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stderr
