"""Layouts on any surface of revolution (issue 17): the sphere and the cylinder written as
surfaces of revolution give today's models exactly; I and A of random profiles against finite
differences of the masses' angular momentum built in NumPy; Stokes on the cone and a torus;
F = 0 where rho is constant along every moving track; the shipped transplants' track lengths as
arc lengths; bad layouts refused naming the key; the checked-layout record read back."""

from importlib import resources

import numpy as np
import pytest
import sympy as sp
from scipy import integrate

from curvedswim import ShapeDynamics, load_layout
from curvedswim.model.layout_schema import LayoutError
from curvedswim.model.source import source_digest

LAYOUTS = resources.files("curvedswim") / "layouts"
PAPER = (LAYOUTS / "paper2022.toml").read_text(encoding="utf-8")
CYLINDER = (LAYOUTS / "cylinder2022.toml").read_text(encoding="utf-8")
CONE = (LAYOUTS / "cone2022.toml").read_text(encoding="utf-8")


def written(tmp_path, text, name="layout.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def sphere_as_revolution() -> str:
    """paper2022 on the surface of revolution rho = R cos u, z = R sin u (u the latitude)."""
    text = PAPER.replace(
        'kind = "sphere"',
        'kind = "revolution"\ncoordinate = "u"\nrho = "R * cos(u)"\nz = "R * sin(u)"',
    )
    return text.replace("latitude = ", "profile = ")


def cylinder_as_revolution() -> str:
    """cylinder2022 on the surface of revolution rho = R, z = u (u the height)."""
    text = CYLINDER.replace(
        'kind = "cylinder"', 'kind = "revolution"\ncoordinate = "u"\nrho = "R"\nz = "u"'
    )
    return text.replace("angle = ", "longitude = ").replace("height = ", "profile = ")


# -- the sphere and the cylinder, written as surfaces of revolution ----------------------------


@pytest.mark.parametrize(
    "name,text", [("paper2022", sphere_as_revolution), ("cylinder2022", cylinder_as_revolution)]
)
def test_sphere_and_cylinder_as_revolution_give_the_same_model(name, text, tmp_path):
    today = ShapeDynamics(load_layout(name))
    revolution = ShapeDynamics(load_layout(written(tmp_path, text())))
    assert revolution.layout.surface.kind == "revolution"
    assert revolution.shape == today.shape
    assert sp.simplify(revolution.inertia_zz - today.inertia_zz) == 0
    for mine, theirs in zip(revolution.connection, today.connection, strict=True):
        assert sp.simplify(mine - theirs) == 0
    difference = (revolution.curvature - today.curvature).applyfunc(sp.simplify)
    assert difference == sp.zeros(2, 2)
    if name == "paper2022":  # the guard: the curvature compared is not zero on both
        assert sp.simplify(today.curvature[0, 1]) != 0


# -- random profiles against finite differences of L_z -------------------------------------------


class RandomRevolution:
    """A random smooth profile rho(u) > 0, z(u), random masses by longitude and profile: its
    TOML text, and the masses' positions written here in NumPy from the same formulas."""

    def __init__(self, seed: int, n_shape: int):
        rng = np.random.default_rng(seed)
        self.radius = float(rng.uniform(0.3, 1.2))
        r1, r2, z1, z2 = (float(x) for x in rng.uniform(0.1, 0.4, 4))
        k = float(rng.uniform(0.5, 2.0))
        R = self.radius
        # rho >= R (1 - r1) > 0 for every u; z increasing, so the profile is a curve
        self.rho = lambda u: R * (1 + r1 * np.sin(k * u / R) + r2 * (u / R) ** 2)
        self.z = lambda u: u + z1 * R * np.sin(u / R) * z2
        rho = f"R * (1 + {r1!r} * sin({k!r} * w / R) + {r2!r} * (w / R)**2)"
        z = f"w + {z1!r} * R * sin(w / R) * {z2!r}"
        self.names = [f"s{j + 1}" for j in range(n_shape)]
        self.lower = -rng.uniform(0.2, 0.5, n_shape)
        self.upper = rng.uniform(0.2, 0.5, n_shape)
        self.body_inertia = float(rng.uniform(0.01, 0.1))
        lines = [
            f'name = "random_revolution_{seed}"',
            "[surface]",
            'kind = "revolution"',
            f"radius = {R!r}",
            'coordinate = "w"',
            f'rho = "{rho}"',
            f'z = "{z}"',
        ]
        for j, name in enumerate(self.names):
            lines += [
                f"[shape.{name}]",
                f"min = {float(self.lower[j])!r}",
                f"max = {float(self.upper[j])!r}",
            ]
        self.masses = []
        for i in range(int(rng.integers(2, 5))):
            mass = float(rng.uniform(0.05, 0.3))
            a, b = (int(x) for x in rng.integers(0, n_shape, 2))
            c = [float(x) for x in rng.uniform(-0.8, 0.8, 6)]
            longitude = f"{c[0]!r} + {c[1]!r}*{self.names[a]} + {c[2]!r}*sin({self.names[b]})"
            profile = f"{c[3]!r}*R + {c[4]!r}*R*{self.names[b]} + {c[5]!r}*R*{self.names[a]}**2"
            lines += [
                "[[mass]]",
                f'name = "mass_{i}"',
                f"mass = {mass!r}",
                f'longitude = "{longitude}"',
                f'profile = "{profile}"',
            ]

            def position(s, a=a, b=b, c=c):
                longitude = c[0] + c[1] * s[a] + c[2] * np.sin(s[b])
                u = c[3] * R + c[4] * R * s[b] + c[5] * R * s[a] ** 2
                return np.array(
                    [self.rho(u) * np.cos(longitude), self.rho(u) * np.sin(longitude), self.z(u)]
                )

            self.masses.append((mass, position))
        lines += ["[[body]]", 'name = "frame"', f"inertia_zz = {self.body_inertia!r}"]
        self.text = "\n".join(lines) + "\n"

    def angular_momentum(self, s, phi_dot, s_dot, h=1e-6):
        """L_z = sum m (r x r_dot)_z + I_body phi_dot at phi = 0, r_dot by central differences
        of r(phi, s) = R_z(phi) p(s) along the velocity (phi_dot, s_dot)."""

        def lab(t):
            phi = t * phi_dot
            rotation = np.array(
                [[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]]
            )
            return [rotation @ position(s + t * s_dot) for _, position in self.masses]

        forward, backward, here = lab(h), lab(-h), lab(0.0)
        total = self.body_inertia * phi_dot
        for (mass, _), r, r_plus, r_minus in zip(self.masses, here, forward, backward):
            total += mass * np.cross(r, (r_plus - r_minus) / (2 * h))[2]
        return total


@pytest.mark.parametrize("seed,n_shape", [(0, 2), (1, 3), (4, 2), (7, 3)])
def test_inertia_and_connection_match_finite_differences(seed, n_shape, tmp_path):
    random = RandomRevolution(seed, n_shape)
    model = ShapeDynamics(load_layout(written(tmp_path, random.text)))
    inertia = sp.lambdify(model.shape, model.evaluate(model.inertia_zz), "numpy")
    connection = sp.lambdify(model.shape, list(map(model.evaluate, model.connection)), "numpy")
    rng = np.random.default_rng(seed + 100)
    for _ in range(5):
        s = rng.uniform(random.lower, random.upper)
        zero = np.zeros(n_shape)
        expected_I = random.angular_momentum(s, 1.0, zero)
        expected_A = [random.angular_momentum(s, 0.0, np.eye(n_shape)[j]) for j in range(n_shape)]
        assert float(inertia(*s)) == pytest.approx(expected_I, rel=1e-8)
        scale = max(1.0, max(abs(x) for x in expected_A))
        np.testing.assert_allclose(
            np.array(connection(*s), float), expected_A, rtol=1e-7, atol=1e-9 * scale
        )


# -- Stokes: the phase of a small loop is the area integral of F ---------------------------------


@pytest.mark.parametrize("name", ["cone2022", "torus2022", "torus2022_inner", "catenoid2022"])
def test_the_phase_of_a_small_loop_is_the_area_integral_of_the_curvature(name):
    model = ShapeDynamics(load_layout(name))
    omega = sp.lambdify(model.shape, list(map(model.evaluate, model.local_connection)), "numpy")
    F = sp.lambdify(model.shape, model.evaluate(model.curvature[0, 1]), "numpy")
    centre, radius = np.array([0.05, 0.35]), 0.2  # inside the box (theta_h, theta_v)

    def along_loop(t):  # -A.s_dot/I on the circle, counter-clockwise in the (s1, s2) plane
        s = centre + radius * np.array([np.cos(t), np.sin(t)])
        s_dot = radius * np.array([-np.sin(t), np.cos(t)])
        return float(np.dot(np.array(omega(*s), float), s_dot))

    phase, _ = integrate.quad(along_loop, 0, 2 * np.pi, epsabs=1e-14, epsrel=1e-12)
    area, _ = integrate.dblquad(
        lambda r, t: F(*(centre + r * np.array([np.cos(t), np.sin(t)]))) * r,
        0,
        2 * np.pi,
        0,
        radius,
        epsabs=1e-14,
        epsrel=1e-11,
    )
    assert abs(phase) > 1e-4  # a swimmer: the loop moves the body
    assert phase == pytest.approx(area, rel=1e-8)


def test_rho_constant_along_every_moving_track_gives_no_curvature_and_a_cone_does(tmp_path):
    # a cylinder whose height is not the arc length: rho = R everywhere the masses go
    text = cylinder_as_revolution().replace('z = "u"', 'z = "u + u**3 / R**2"')
    flat = ShapeDynamics(load_layout(written(tmp_path, text)))
    cone = ShapeDynamics(load_layout("cone2022"))
    theta_h, theta_v = np.meshgrid(np.linspace(-0.35, 0.35, 7), np.linspace(0, 0.7, 9))
    for model, vanishes in ((flat, True), (cone, False)):
        F = sp.lambdify(model.shape, model.evaluate(model.curvature[0, 1]), "numpy")
        values = np.broadcast_to(F(theta_h, theta_v), theta_h.shape)
        assert (sp.simplify(model.curvature[0, 1]) == 0) is vanishes
        assert bool(np.abs(values).max() == 0) is vanishes
    assert np.abs(values[1:]).min() > 0  # the cone's F vanishes only at theta_v = 0


# -- the shipped transplants ---------------------------------------------------------------------


TRANSPLANTS = {  # name: rho on the horizontal motors' parallel, in R
    "cone2022": 1.0,
    "torus2022": 3.0,
    "torus2022_inner": 1.0,
    "catenoid2022": 1.0,
    "disc2022": 1.0,
}


@pytest.mark.parametrize("name", sorted(TRANSPLANTS))
def test_the_transplanted_tracks_have_the_papers_lengths(name):
    layout = load_layout(name)
    u, rho, z = layout.profile_curve
    R = layout.values[layout.radius]
    numeric = {
        key: sp.lambdify(u, expr.subs(layout.values)) for key, expr in (("rho", rho), ("z", z))
    }
    speed = {
        key: sp.lambdify(u, sp.diff(expr, u).subs(layout.values))
        for key, expr in (("rho", rho), ("z", z))
    }
    masses = {mass.name: mass.coordinates for mass in layout.masses}
    theta_h, theta_v = layout.shape_symbols
    values = dict(layout.values)
    u0 = float(masses["horizontal_east"]["profile"].subs(values))
    assert numeric["rho"](u0) == pytest.approx(TRANSPLANTS[name] * R, rel=1e-12)
    assert float(masses["horizontal_west"]["profile"].subs(values)) == u0
    for s_v in (0.0, 0.3, 0.7):  # theta_v across its range: arc length R theta_v each way
        for mass in ("vertical_north", "vertical_south"):
            u_mass = float(masses[mass]["profile"].subs(values).subs(theta_v, s_v))
            length, _ = integrate.quad(
                lambda w: np.hypot(speed["rho"](w), speed["z"](w)), u0, u_mass, epsrel=1e-12
            )
            assert abs(length) == pytest.approx(R * s_v, rel=1e-9, abs=1e-12)
            assert float(masses[mass]["longitude"]) == 0.0  # the boom's meridian
    east = masses["horizontal_east"]["longitude"] - masses["horizontal_west"]["longitude"]
    assert (
        float(east) == pytest.approx(0.7, rel=1e-15)
        and theta_h in masses["horizontal_east"]["longitude"].free_symbols
    )
    track = layout.bodies[0]
    assert float(track.centre[0].subs(values)) == pytest.approx(numeric["rho"](u0), rel=1e-12)
    assert [float(x.subs(values)) for x in track.centre[1:]] == [0.0, 0.0]
    assert layout.shape[0].min == -0.35 and layout.shape[1].max == 0.7


def test_the_track_centre_is_read_and_the_paper_robots_keep_their_model():
    for name in ("paper2022", "cylinder2022"):
        layout = load_layout(name)
        assert layout.bodies[0].centre == sp.Matrix([layout.radius, 0, 0])
    assert load_layout("three_arms").bodies[0].centre is None


# -- bad layouts ---------------------------------------------------------------------------------


BAD = [
    (("R - u * sin(beta)", "R - 2 * u"), r"surface\.rho: is negative.*vertical_north"),
    (
        (
            '"R - u * sin(beta)"      # m, distance from the axis\nz = "u * cos(beta)"',
            '"R"\nz = "0"',
        ),
        r"surface\.rho: neither rho nor z uses the profile coordinate u",
    ),
    (('profile = "R * theta_v"\n', ""), r"mass\[0\] \(vertical_north\)\.profile: missing"),
    (
        ('profile = "R * theta_v"', 'latitude = "theta_v"'),
        r"mass\[0\] \(vertical_north\)\.latitude: is a sphere coordinate; on a surface of revolution",
    ),
    (('motion = "rotation_z"', 'motion = "so3"'), r"motion: .*so3.* is for a sphere"),
    (
        ('coordinate = "u"', 'coordinate = "u"\nprofile_kind = "x"'),
        r"surface\.profile_kind: unknown key",
    ),
    (
        ('coordinate = "u" ', 'coordinate = "beta" '),
        r"surface\.coordinate: 'beta' is already a parameter",
    ),
    (
        ('coordinate = "u" ', 'coordinate = "theta_v" '),
        r"surface\.coordinate: 'theta_v' is already a shape",
    ),
    (('coordinate = "u" ', 'coordinate = "pi" '), r"surface\.coordinate: 'pi' is reserved"),
    (("R - u * sin(beta)", "R - theta_v"), r"surface\.rho: .*undeclared symbol\(s\) theta_v"),
    (
        ("R - u * sin(beta)", "sqrt(u - R)"),
        r"surface\.rho: is not a finite real number.*vertical_north",
    ),
    (('coordinate = "u" ', ""), r"surface\.coordinate: missing"),
    (
        ('profile = "R * theta_v"', 'position = ["R", "0", "R * theta_v"]'),
        r"mass\[0\] \(vertical_north\)\.position: not on a surface of revolution",
    ),
    (
        ('centre = ["R", "0", "0"]', 'centre = ["R", "0"]'),
        r"body\[0\] \(track\)\.centre: must be a list",
    ),
    (
        ('centre = ["R", "0", "0"]', 'centre = ["R", "theta_v", "0"]'),
        r"body\[0\] \(track\)\.centre\[1\]: .*undeclared symbol\(s\) theta_v",
    ),
    (
        ('centre = ["R", "0", "0"]', 'centre = ["R", "log(0)", "0"]'),
        r"body\[0\] \(track\)\.centre\[1\]: must be a finite real number",
    ),
]


@pytest.mark.parametrize("change,message", BAD)
def test_bad_revolution_layouts_are_refused_naming_the_key(change, message, tmp_path):
    old, new = change
    assert old in CONE
    path = written(tmp_path, CONE.replace(old, new, 1))
    with pytest.raises(LayoutError, match=message) as refused:
        load_layout(path)
    assert str(refused.value).startswith(str(path))


@pytest.mark.parametrize(
    "key,value,message",
    [
        (
            "profile",
            '"theta_v"',
            r"mass\[0\] \(vertical_north\)\.profile: is a revolution coordinate",
        ),
        ("rho", '"R"', r"surface\.rho: is only for kind = \"revolution\""),
    ],
)
def test_revolution_keys_on_a_sphere_are_refused(key, value, message, tmp_path):
    if key == "profile":
        text = PAPER.replace('latitude = "theta_v"', f"profile = {value}", 1)
    else:
        text = PAPER.replace('kind = "sphere"', f'kind = "sphere"\n{key} = {value}')
    with pytest.raises(LayoutError, match=message):
        load_layout(written(tmp_path, text))


# -- the checked-layout record -------------------------------------------------------------------


def test_a_checked_revolution_layout_is_read_back_from_its_record(tmp_path, monkeypatch):
    from curvedswim.store import model_cache

    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CURVEDSWIM_NO_MODEL_CACHE", raising=False)
    path = written(tmp_path, CONE)
    fresh = load_layout(path)
    assert not fresh.deferred
    record = model_cache.checks(fresh.content_hash, code=source_digest())
    assert any(key.endswith(".profile rho") for key in record)
    low, high = record["mass[0] (vertical_north).profile rho"]
    R, beta = 0.46, np.pi / 6  # rho = R (1 - theta_v sin beta) over theta_v in [0, 0.7]
    assert low == pytest.approx(R * (1 - 0.7 * np.sin(beta)), rel=1e-12)
    assert high == pytest.approx(R, rel=1e-12)
    again = load_layout(path)
    assert again.deferred
    assert again.surface == fresh.surface and again.surface.rho == "R - u * sin(beta)"
    assert again.surface.coordinate == "u" and isinstance(again.surface.z, str)
    assert again.deferred  # the surface is there without SymPy
    assert again.profile_curve == fresh.profile_curve
    assert again == fresh
    model, expected = ShapeDynamics(again), ShapeDynamics(fresh)
    assert sp.simplify(model.curvature[0, 1] - expected.curvature[0, 1]) == 0
