"""A surface kind is one class: a cone defined in this module (its key ``half_angle``, its
coordinates ``longitude`` and ``slant``, its profile rho = R - u sin(beta), z = u cos(beta)),
registered, loads a layout, is checked over the shape box, drawn, and runs through simulate,
steady, sweep and optimize, each against the same robot written as ``kind = "revolution"``
(the shipped cone2022, whose profile is parsed from its text) and I(s), A(s) against NumPy;
unregistered afterwards, its kind is refused naming the known ones.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
import pytest

from curvedswim.model.layout import load_layout
from curvedswim.model.layout_schema import LayoutError, mass_keys, surface_keys
from curvedswim.model.surfaces import SURFACES, Surface, SurfaceKindError, register_surface
from curvedswim.scenario import Scenario
from curvedswim.swimmer import Swimmer

BETA = math.pi / 6  # rad, cone2022's half-angle
CONE2022 = (resources.files("curvedswim") / "layouts" / "cone2022.toml").read_text("utf-8")
REVOLUTION_SURFACE = """kind = "revolution"
radius = 0.46                  # m, R
coordinate = "u"               # m, arc length along the profile from rho = R
rho = "R - u * sin(beta)"      # m, distance from the axis
z = "u * cos(beta)"            # m, height
"""


@dataclass(frozen=True)
class Cone(Surface):
    """A cone through the circle rho = R: u the arc length from it along a generator (m)."""

    half_angle: float = field(metadata={"what": "in rad, between the surface and its axis"})

    kind = "cone"
    noun = "cone"
    coordinates = ("longitude", "slant")

    def profile(self, R, u, ops):
        return R - u * ops.sin(self.half_angle), u * ops.cos(self.half_angle)


def cone_text(half_angle: float = BETA, vertical: str = "R * theta_v") -> str:
    """cone2022 written on the registered kind: the same masses, by longitude and slant."""
    assert REVOLUTION_SURFACE in CONE2022  # the text replaced is there
    surface = f'kind = "cone"\nradius = 0.46\nhalf_angle = {half_angle!r}\n'
    text = CONE2022.replace(REVOLUTION_SURFACE, surface).replace("profile = ", "slant = ")
    return text.replace('slant = "R * theta_v"', f'slant = "{vertical}"')


@pytest.fixture
def cone():
    register_surface(Cone)
    try:
        yield Cone
    finally:
        SURFACES.unregister("cone")


@pytest.fixture
def cone_file(cone, tmp_path):
    path = tmp_path / "cone_kind.toml"
    path.write_text(cone_text(), encoding="utf-8")
    return path


@pytest.fixture
def no_cache(monkeypatch):
    """Every load checks the text in full (no record of an earlier run is trusted)."""
    monkeypatch.setenv("CURVEDSWIM_NO_MODEL_CACHE", "1")


def test_the_kind_is_read_and_refused_once_unregistered(cone_file, no_cache):
    layout = load_layout(cone_file)
    assert isinstance(layout.surface, Cone) and layout.surface.half_angle == BETA
    assert [m.coordinates.keys() for m in layout.masses][0] == {"longitude", "slant"}
    SURFACES.unregister("cone")
    try:
        with pytest.raises(
            LayoutError, match=r"surface\.kind: must be one of sphere, cylinder, revolution, "
        ):
            load_layout(cone_file)
        with pytest.raises(SurfaceKindError, match="sphere, cylinder, revolution, not 'cone'"):
            SURFACES["cone"]
    finally:
        register_surface(Cone)


def test_its_keys_and_coordinates_are_checked_by_name(cone, tmp_path, no_cache):
    path = tmp_path / "bad.toml"
    cases = [
        (cone_text().replace("half_angle = ", "# "), r'surface\.half_angle: missing .*"cone".*rad'),
        (cone_text().replace(f"half_angle = {BETA!r}", 'half_angle = "wide"'),
         r"surface\.half_angle: must be a number"),
        (cone_text().replace('slant = "0"', 'latitude = "0"', 1), r"\.latitude: is a sphere "
         "coordinate; on a cone use longitude and slant"),
        (cone_text().replace('longitude = "0"', 'position = ["R", "0", "0"]', 1),
         r"\.position: not on a cone .*give longitude and slant"),
        (cone_text().replace('motion = "rotation_z"', 'motion = "so3"'), r"motion: .*on a cone"),
        (CONE2022.replace('z = "u * cos(beta)"', 'z = "u * cos(beta)"\nhalf_angle = 0.5'),
         r'surface\.half_angle: is only for kind = "cone"'),
        # past the apex (u = 2 R): rho < 0, named at the mass's slant
        (cone_text(vertical="3 * R * theta_v"),
         r"mass\[0\] \(vertical_north\)\.slant: rho is negative .* distance from the axis"),
    ]
    for text, message in cases:
        path.write_text(text, encoding="utf-8")
        with pytest.raises(LayoutError, match=message):
            load_layout(path)


def test_a_kind_that_does_not_describe_itself_is_refused(cone):
    with pytest.raises(SurfaceKindError, match="registered already"):
        register_surface(Cone)

    @dataclass(frozen=True)
    class Nameless(Surface):
        noun = "thing"
        coordinates = ("longitude", "slant")

    with pytest.raises(TypeError, match="lower-case"):
        register_surface(Nameless)
    with pytest.raises(TypeError, match="two coordinate names"):
        register_surface(dataclass(frozen=True)(type("Bad", (Surface,), {
            "kind": "bad", "noun": "bad", "coordinates": ("longitude", "mass")})))
    assert "bad" not in SURFACES and "" not in SURFACES


@pytest.fixture
def swimmers(cone_file, no_cache):
    """(the cone kind's swimmer, cone2022's), the same robot."""
    return Swimmer.from_layout(cone_file), Swimmer.from_layout("cone2022")


def numpy_inertia_and_coupling(s):
    """I(s) (kg m^2) and A(s) (kg m^2, per rad) of cone2022 written here from its masses:
    I = sum m rho^2 + I_track, A_j = sum m rho^2 d(longitude)/ds_j, rho = R - u sin(beta)."""
    R, m_v, m_h, m_track = 0.46, 0.116, 0.116, 0.388
    theta_h, theta_v = s
    rho_vertical = [R - R * theta_v * math.sin(BETA), R + R * theta_v * math.sin(BETA)]
    inertia = m_v * sum(r * r for r in rho_vertical) + 2 * m_h * R * R + m_track * R * R
    return inertia, np.array([2 * m_h * R * R, 0.0])  # only the horizontal motors turn


def test_inertia_and_coupling_are_the_revolutions_and_numpys(swimmers):
    mine, revolution = (swimmer.numeric for swimmer in swimmers)
    rng = np.random.default_rng(24)
    for s in rng.uniform([-0.35, 0.0], [0.35, 0.7], (6, 2)):
        inertia, coupling = numpy_inertia_and_coupling(s)
        assert float(mine.inertia_zz(s)) == pytest.approx(inertia, rel=1e-13)
        assert float(revolution.inertia_zz(s)) == pytest.approx(inertia, rel=1e-13)
        for j, direction in enumerate(np.eye(2)):
            coupled = float(mine.internal_momentum(s, direction))
            assert coupled == pytest.approx(coupling[j], rel=1e-13, abs=1e-15)
            assert coupled == pytest.approx(float(revolution.internal_momentum(s, direction)),
                                            rel=1e-13, abs=1e-15)


def test_the_box_check_and_the_drawing_are_the_revolutions(cone_file, no_cache):
    from curvedswim import ShapeDynamics
    from curvedswim.model.layout_box import check_on_surface
    from curvedswim.viz.scene_tracks import draw_surface, track_curves

    mine, revolution = load_layout(cone_file), load_layout("cone2022")
    found, expected = check_on_surface(mine), check_on_surface(revolution)
    for name, span in expected.items():  # the profile's rho and z at each mass
        key = name.replace(".profile", ".slant") if name.endswith(".profile") else name
        assert found[key] == pytest.approx(span, rel=1e-13, abs=1e-15)
    assert found.keys() >= {k for k in expected if "profile " in k}

    class Axis:
        def __init__(self):
            self.drawn = []

        def plot_wireframe(self, *arrays, **style):
            self.drawn.append(arrays)

        def plot(self, *arrays, **style):
            pass

    drawings = []
    for layout in (mine, revolution):
        axis = Axis()
        z_range = draw_surface(axis, layout, track_curves(ShapeDynamics(layout)))
        drawings.append((z_range, axis.drawn[0]))
    assert drawings[0][0] == pytest.approx(drawings[1][0], rel=1e-13)
    for drawn, expected in zip(drawings[0][1], drawings[1][1], strict=True):
        np.testing.assert_allclose(drawn, expected, rtol=1e-13, atol=1e-15)


def test_simulate_and_steady_give_the_revolutions_phase_per_cycle(swimmers):
    scenario = Scenario(t_end=60.0)
    mine, revolution = (scenario.run(swimmer) for swimmer in swimmers)
    assert np.max(np.abs(mine.phi - revolution.phi)) < 1e-9
    assert abs(mine.phi[-1]) > 0.01  # the cone swims: the comparison is not of zeros
    gait = scenario.build_gait(swimmers[0].layout)
    orbits = [swimmer.steady(gait, scenario) for swimmer in swimmers]
    assert orbits[0].phi_ss == pytest.approx(orbits[1].phi_ss, rel=1e-8)
    assert orbits[0].floquet_max < 1


def test_a_sweep_gives_the_single_runs(swimmers):
    from curvedswim.sweeps.sweep import run_sweep

    scenario = Scenario(t_end=20.0)
    values = [2e-3, 5e-3]
    result = run_sweep(swimmers[0].numeric, scenario, "tau_c", values, workers=1, compile=False)
    for row, value in zip(result.rows, values):
        single = scenario.replace(tau_c=value).run(swimmers[1])
        assert float(row["phi_end"]) == pytest.approx(single.phi[-1], abs=1e-9)
    assert float(result.rows[0]["phi_end"]) != pytest.approx(float(result.rows[1]["phi_end"]))


def test_optimize_finds_the_revolutions_optimum(swimmers):
    from curvedswim.optimal import GaitProblem, optimize

    problem = GaitProblem(v_max=0.3, a_max=0.3, intervals=24)
    mine, revolution = (optimize(swimmer.numeric, problem) for swimmer in swimmers)
    assert mine.ipopt_status == revolution.ipopt_status == "Solve_Succeeded"
    assert abs(mine.displacement) > 1e-3
    assert mine.displacement == pytest.approx(revolution.displacement, rel=1e-6)
    assert mine.resimulated["relative_gap"] < 1e-2


def test_the_kind_is_a_dataclass_whose_fields_are_its_keys(cone):
    assert Cone.keys() == ("half_angle",)
    assert [f.name for f in dataclasses.fields(Cone)] == ["radius", "half_angle"]
    assert Cone(0.46, BETA).described == "cone of radius R"
    assert "slant" in mass_keys() and "half_angle" in surface_keys()
