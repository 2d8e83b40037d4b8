"""Animations: valid GIFs with the frames asked for, the sphere | cylinder mode, the
tracks and the masses where the model puts them, clear errors (no ffmpeg for .mp4, bad
names) raised before any work, and atomic writes."""

import math
import shutil

import numpy as np
import pytest
from PIL import Image

from conftest import RandomLayout
from curvedswim import ShapeDynamics, Swimmer, load_layout
from curvedswim import animate as animation_module
from curvedswim.animate import (AnimatedRun, AnimationError, animate, animate_scenario, prepare, snapshot,
                                track_curves)
from curvedswim.gaits import GaitError, paper_gait
from curvedswim.scenario import Scenario

R = 0.46


def frames_of(path):
    with Image.open(path) as image:
        assert image.format == "GIF"
        count = image.n_frames
        size = image.size
        image.seek(count - 1)  # every frame decodes
        image.load()
    return count, size


def leftovers(folder, keep):
    return sorted(entry.name for entry in folder.iterdir() if entry.name not in keep)


def test_a_tiny_gif_has_the_frames_asked_for(tmp_path):
    out = animate_scenario("paper2022", Scenario(), tmp_path / "swim.gif", cycles=1, fps=5, frames=3)
    assert out == tmp_path / "swim.gif"
    count, size = frames_of(out)
    assert count == 3
    assert size == (640, 304)
    assert leftovers(tmp_path, {"swim.gif"}) == []  # no temporary file left behind


def test_sphere_and_cylinder_side_by_side(tmp_path):
    out = animate_scenario("paper2022", Scenario(friction="none"), tmp_path / "compare.gif", frames=2,
                           compare_cylinder=True)
    count, size = frames_of(out)
    assert count == 2
    assert size == (960, 304)  # two 3-D panels and the phi / shape column


def test_the_low_level_api_takes_a_layout_a_gait_and_a_comparison(tmp_path):
    gait = paper_gait(load_layout("paper2022"))
    out = animate("paper2022", gait, None, gait.period / 2, tmp_path / "low.gif", fps=4, frames=2,
                  compare=["cylinder2022"])
    assert frames_of(out) == (2, (960, 304))


def test_default_frames_follow_the_cycles(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(animation_module, "_write", lambda scene, out, fps, dpi: seen.setdefault("n", len(scene.times)))
    animate_scenario("paper2022", Scenario(), tmp_path / "x.gif", cycles=2, frames_per_cycle=5)
    assert seen["n"] == 2 * 5 + 1


def test_mp4_without_ffmpeg_is_refused_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name, *args, **kwargs: None)
    monkeypatch.setattr(animation_module, "prepare", lambda *args, **kwargs: pytest.fail("simulated anyway"))
    with pytest.raises(AnimationError, match=r"ffmpeg.*PATH.*\.gif"):
        animate_scenario("paper2022", Scenario(), tmp_path / "swim.mp4", frames=2)
    assert leftovers(tmp_path, set()) == []


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not on PATH")
def test_mp4_with_ffmpeg(tmp_path):
    out = animate_scenario("paper2022", Scenario(), tmp_path / "swim.mp4", frames=3)
    assert out.stat().st_size > 0


@pytest.mark.parametrize("name", ["swim.png", "swim"])
def test_other_file_kinds_are_refused(tmp_path, name):
    with pytest.raises(AnimationError, match=r"\.gif or \.mp4"):
        animate_scenario("paper2022", Scenario(), tmp_path / name, frames=2)


@pytest.mark.parametrize("changes, message", [
    ({"cycles": 0}, "cycles"), ({"fps": 0}, "fps"), ({"frames": 0}, "frames"), ({"fps": 2.5}, "fps")])
def test_bad_settings_are_refused(tmp_path, changes, message):
    with pytest.raises(AnimationError, match=message):
        animate_scenario("paper2022", Scenario(), tmp_path / "x.gif", **changes)


def test_compare_cylinder_needs_a_sphere(tmp_path):
    with pytest.raises(AnimationError, match="already on a cylinder"):
        animate_scenario("cylinder2022", Scenario(), tmp_path / "x.gif", frames=2, compare_cylinder=True)


def test_a_gait_outside_the_limits_is_refused(tmp_path):
    with pytest.raises(GaitError, match="limits"):
        animate_scenario("paper2022", Scenario(amplitude_v=0.5), tmp_path / "x.gif", frames=2)


def test_a_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    out = tmp_path / "swim.gif"
    out.write_bytes(b"old")
    original = animation_module._Scene.draw

    def draw(scene, frame):
        if frame == 1:
            raise RuntimeError("interrupted")
        return original(scene, frame)

    monkeypatch.setattr(animation_module._Scene, "draw", draw)
    with pytest.raises(RuntimeError, match="interrupted"):
        animate_scenario("paper2022", Scenario(), out, frames=3)
    assert out.read_bytes() == b"old"
    assert leftovers(tmp_path, {"swim.gif"}) == []


def test_paper_tracks_are_the_papers_arcs():
    tracks = track_curves(ShapeDynamics(load_layout("paper2022")))
    assert set(tracks) == {"vertical_north", "vertical_south", "horizontal_east", "horizontal_west"}
    for curves in tracks.values():
        assert len(curves) == 1  # each motor moves along one variable: one arc
        assert np.allclose(np.linalg.norm(curves[0], axis=0), R)
    north, east = tracks["vertical_north"][0], tracks["horizontal_east"][0]
    assert np.allclose(north[:, 0], [R, 0, 0]) and np.allclose(north[:, -1], [R * math.cos(0.7), 0, R * math.sin(0.7)])
    assert np.allclose(east[2], 0.0)  # on the equator, longitudes 0 .. 0.7
    assert np.allclose(np.arctan2(east[1], east[0])[[0, -1]], [0.0, 0.7])


def test_a_mass_on_two_variables_gets_the_edges_of_its_box(tmp_path):
    random = RandomLayout(1, "sphere", 2)
    model = ShapeDynamics(load_layout(random.write(tmp_path)))
    for name, curves in track_curves(model).items():
        assert len(curves) in (1, 2, 4), name
        for curve in curves:
            assert np.allclose(np.linalg.norm(curve, axis=0), random.radius)


def test_masses_are_drawn_where_the_run_puts_them():
    layout = load_layout("paper2022")
    gait = paper_gait(layout)
    animated = prepare(layout, gait, None, gait.period)
    figure = snapshot(animated, 0.3 * gait.period)
    body = figure.axes[0]
    phi = float(animated.phi_at(0.3 * gait.period))
    s = gait(0.3 * gait.period)[0]
    theta_h, theta_v = s
    expected_east = R * np.array([math.cos(theta_h + 0.35 + phi), math.sin(theta_h + 0.35 + phi), 0.0])
    expected_north = R * np.array([math.cos(theta_v) * math.cos(phi), math.cos(theta_v) * math.sin(phi),
                                   math.sin(theta_v)])
    drawn = [np.array(line.get_data_3d()).ravel() for line in body.lines if line.get_marker() == "o"]
    assert any(np.allclose(point, expected_east) for point in drawn)
    assert any(np.allclose(point, expected_north) for point in drawn)
    assert abs(phi) > 1e-3  # the body has turned, so the check sees the rotation


def test_prepare_takes_a_swimmer_and_gives_an_animated_run():
    swimmer = Swimmer.from_layout("paper2022")
    gait = Scenario().build_gait(swimmer.layout)
    animated = prepare(swimmer, gait, None, gait.period / 4)
    assert isinstance(animated, AnimatedRun) and animated.numeric is swimmer.numeric
    assert prepare("paper2022", gait, None, gait.period / 4).numeric is swimmer.numeric  # one model per layout
    assert animation_module.Swimmer is AnimatedRun  # the deprecated name still imports


def test_a_free_layout_is_refused_in_plain_words():
    gait = paper_gait(load_layout("paper2022"))
    with pytest.raises(AnimationError, match=r"rotation_z.*so3"):
        prepare("paper2022_free", gait, None, 1.0)
    with pytest.raises(AnimationError, match="expected a Swimmer"):
        prepare(42, gait, None, 1.0)
