"""Shared helpers: random layouts written as TOML, with the same mass positions
built independently in NumPy so a test can check the derivation against them."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from curvedswim import ShapeDynamics, load_layout


GENERATED = Path(__file__).resolve().parent.parent / "generated"


def generated_module(name: str):
    """The committed generated/NAME_model.py, imported from its file."""
    spec = importlib.util.spec_from_file_location(f"generated_{name}", GENERATED / f"{name}_model.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def paper():
    return ShapeDynamics(load_layout("paper2022"))


@pytest.fixture(scope="session")
def cylinder():
    return ShapeDynamics(load_layout("cylinder2022"))


class RandomLayout:
    """A random layout: its TOML text and, for each mass, (m, position(s) -> (3,) array)."""

    def __init__(self, seed: int, kind: str, n_shape: int):
        rng = np.random.default_rng(seed)
        self.kind, self.radius = kind, float(rng.uniform(0.2, 1.5))
        self.names = [f"s{j + 1}" for j in range(n_shape)]
        self.lower = -rng.uniform(0.2, 0.5, n_shape)
        self.upper = rng.uniform(0.2, 0.5, n_shape)
        self.body_inertia = float(rng.uniform(0.01, 0.1))
        self.masses = []
        lines = [f'name = "random_{kind}_{seed}"', "[surface]", f'kind = "{kind}"', f"radius = {self.radius!r}"]
        for j, name in enumerate(self.names):
            lines += [f"[shape.{name}]", f"min = {float(self.lower[j])!r}", f"max = {float(self.upper[j])!r}"]
        for i in range(int(rng.integers(2, 5))):
            mass = float(rng.uniform(0.05, 0.3))
            a, b = rng.integers(0, n_shape, 2)
            c = [float(x) for x in rng.uniform(-0.4, 0.4, 4)]  # |second coordinate| < 1.2 < pi/2 over the box
            first = (f"{c[0]!r} + {c[1]!r}*{self.names[a]} + {c[2]!r}*sin({self.names[b]}) "
                     f"+ {c[3]!r}*{self.names[a]}*{self.names[b]}")
            second = f"{c[1]!r} + {c[3]!r}*cos({self.names[a]}) + {c[2]!r}*{self.names[b]}**2"

            def coordinates(s, a=a, b=b, c=c):
                return (c[0] + c[1] * s[a] + c[2] * np.sin(s[b]) + c[3] * s[a] * s[b],
                        c[1] + c[3] * np.cos(s[a]) + c[2] * s[b] ** 2)

            if kind == "sphere":
                keys = ("longitude", "latitude")

                def position(s, coordinates=coordinates, R=self.radius):
                    longitude, latitude = coordinates(s)
                    return R * np.array([np.cos(latitude) * np.cos(longitude),
                                         np.cos(latitude) * np.sin(longitude), np.sin(latitude)])
            else:
                keys = ("angle", "height")

                def position(s, coordinates=coordinates, R=self.radius):
                    angle, height = coordinates(s)
                    return np.array([R * np.cos(angle), R * np.sin(angle), height])

            self.masses.append((mass, position))
            lines += ["[[mass]]", f'name = "m{i}"', f"mass = {mass!r}",
                      f'{keys[0]} = "{first}"', f'{keys[1]} = "{second}"']
        lines += ["[[body]]", 'name = "frame"', f"inertia_zz = {self.body_inertia!r}"]
        self.text = "\n".join(lines) + "\n"

    def write(self, folder) -> str:
        path = folder / "random.toml"
        path.write_text(self.text)
        return str(path)

    def angular_momentum_z(self, s, s_dot, phi_dot, phi=0.3, step=1e-6) -> float:
        """L_z = sum m (r x dr/dt)_z of the lab positions R_z(phi + phi_dot t) p(s + s_dot t)
        at t = 0, with dr/dt by central differences; plus the body's I_b phi_dot."""

        def lab(t):
            angle = phi + phi_dot * t
            turn = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
            return [turn @ position(s + s_dot * t) for _, position in self.masses]

        ahead, behind, now = lab(step), lab(-step), lab(0.0)
        total = self.body_inertia * phi_dot
        for (mass, _), r, r_plus, r_minus in zip(self.masses, now, ahead, behind):
            velocity = (r_plus - r_minus) / (2 * step)
            total += mass * np.cross(r, velocity)[2]
        return total


@pytest.fixture
def progress_bars(monkeypatch):
    """The tqdm bars a test makes, recorded instead of drawn: each with the settings it was
    made with and the counts it was updated by."""
    bars = []

    class Recorder:
        def __init__(self, **settings):
            self.settings, self.updates = settings, []
            bars.append(self)

        def update(self, count):
            self.updates.append(count)

        def close(self):
            pass

    monkeypatch.setattr("tqdm.tqdm", Recorder)
    return bars
