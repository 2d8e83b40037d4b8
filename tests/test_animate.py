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
from curvedswim.viz import animate as animation_module
from curvedswim.viz.animate import (AnimatedRun, AnimationError, animate, animate_scenario, prepare, snapshot,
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
    assert size == (960, 520)
    assert leftovers(tmp_path, {"swim.gif"}) == []  # no temporary file left behind


def test_sphere_and_cylinder_side_by_side(tmp_path):
    out = animate_scenario("paper2022", Scenario(friction="none"), tmp_path / "compare.gif", frames=2,
                           compare_cylinder=True)
    count, size = frames_of(out)
    assert count == 2
    assert size == (1300, 520)  # two 3-D panels and the phi / shape columns


def test_the_low_level_api_takes_a_layout_a_gait_and_a_comparison(tmp_path):
    gait = paper_gait(load_layout("paper2022"))
    out = animate("paper2022", gait, None, gait.period / 2, tmp_path / "low.gif", fps=4, frames=2,
                  compare=["cylinder2022"])
    assert frames_of(out) == (2, (1300, 520))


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
    drawn = [np.array(line.get_data_3d()).ravel() for line in body.lines
             if line.get_marker() == "o" and len(line.get_data_3d()[0]) == 1]
    assert any(np.allclose(point, expected_east) for point in drawn)
    assert any(np.allclose(point, expected_north) for point in drawn)
    assert abs(phi) > 1e-3  # the body has turned, so the check sees the rotation


def test_prepare_takes_a_swimmer_and_gives_an_animated_run():
    swimmer = Swimmer.from_layout("paper2022")
    gait = Scenario().build_gait(swimmer.layout)
    animated = prepare(swimmer, gait, None, gait.period / 4)
    assert isinstance(animated, AnimatedRun) and animated.numeric is swimmer.numeric
    assert prepare("paper2022", gait, None, gait.period / 4).numeric is swimmer.numeric  # one model per layout
    assert not hasattr(animation_module, "Swimmer")  # no alias: Swimmer is the robot only


def test_a_free_layout_is_refused_in_plain_words():
    gait = paper_gait(load_layout("paper2022"))
    with pytest.raises(AnimationError, match=r"rotation_z.*so3"):
        prepare("paper2022_free", gait, None, 1.0)
    with pytest.raises(AnimationError, match="expected a Swimmer"):
        prepare(42, gait, None, 1.0)


# -- the frame as teaching material (issue 16, item 6) ----------------------------------------


def scene_of(monkeypatch, tmp_path, scenario, **options):
    """The _Scene animate_scenario would write (nothing is written)."""
    seen = {}
    monkeypatch.setattr(animation_module, "_write", lambda scene, out, fps, dpi: seen.setdefault("scene", scene))
    animate_scenario("paper2022", scenario, tmp_path / "x.gif", frames=4, **options)
    return seen["scene"]


def texts_of(figure):
    from matplotlib.text import Text

    return [text for text in figure.findobj(Text) if text.get_visible() and text.get_text()]


@pytest.mark.parametrize("scenario, words", [
    (Scenario(), ["smoothed Coulomb friction", r"$\tau_C$ = 3.4$\times$10$^{-3}$", r"$\theta_g$ = 1.2$\times$10$^{-4}$ rad"]),
    (Scenario(friction="coulomb", tau_c=0.002, theta_g=0.0), ["Coulomb friction (stick-slip)", r"$\tau_C$ = 2$\times$10$^{-3}$", "no tilt"]),
    (Scenario(friction="none", theta_g=0.0), ["no friction, no tilt"]),
])
def test_the_frame_states_the_environment(monkeypatch, tmp_path, scenario, words):
    scene = scene_of(monkeypatch, tmp_path, scenario)
    header = " ".join(text.get_text() for text in texts_of(scene.figure))
    for word in words:
        assert word in header


def test_a_force_free_snapshot_says_so():
    layout = load_layout("paper2022")
    gait = paper_gait(layout)
    figure = snapshot(prepare(layout, gait, None, gait.period / 4), 0.1)
    assert any("no friction, no tilt" in text.get_text() for text in texts_of(figure))


@pytest.mark.parametrize("compare", [False, True])
def test_no_text_is_clipped_and_the_legends_keep_off_the_data(monkeypatch, tmp_path, compare):
    scene = scene_of(monkeypatch, tmp_path, Scenario(), compare_cylinder=compare)
    figure = scene.figure
    for frame in (0, len(scene.times) - 1):  # the readout is longest at the end
        scene.draw(frame)
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        box = figure.bbox
        for text in texts_of(figure):
            extent = text.get_window_extent(renderer)
            assert (extent.x0 >= box.x0 - 0.5 and extent.y0 >= box.y0 - 0.5
                    and extent.x1 <= box.x1 + 0.5 and extent.y1 <= box.y1 + 0.5), text.get_text()
    data = [axis.get_window_extent(renderer) for axis in figure.axes]
    assert len(scene.legends) == len(scene.swimmers) + 2  # the tracks of each body, phi, the loop
    for legend in scene.legends:
        extent = legend.get_window_extent(renderer)
        assert box.contains(extent.x0, extent.y0) and box.contains(extent.x1, extent.y1)
        for region in data:
            assert not extent.overlaps(region), [t.get_text() for t in legend.get_texts()]
    # every mass's colour is in its body's legend
    for swimmer, legend in zip(scene.swimmers, scene.legends):
        labels = [text.get_text() for text in legend.get_texts()]
        assert all(name.replace("_", " ") in labels for name in swimmer.tracks)


def test_the_net_rotation_readout_is_that_of_an_independent_run(monkeypatch, tmp_path):
    import re

    from curvedswim.dynamics.simulate import simulate

    scenario = Scenario()
    scene = scene_of(monkeypatch, tmp_path, scenario, cycles=2)
    scene.draw(len(scene.times) - 1)
    shown = float(re.search(r"paper2022 ([+-][0-9.]+)°", scene.readout.get_text()).group(1))
    swimmer = Swimmer.from_layout("paper2022")
    gait = scenario.build_gait(swimmer.layout)
    run = simulate(swimmer.numeric, gait, scenario.build_environment(swimmer.numeric), 2 * gait.period,
                   scenario.dt, method=scenario.method)
    expected = math.degrees(run.phi[-1] - run.phi[0])
    assert abs(expected) > 1.0  # the net motion the readout is there to show
    assert shown == pytest.approx(expected, abs=0.006)


def test_phi_bar_is_drawn_bold_over_the_raw_phi_and_alone_on_its_own_scale(monkeypatch, tmp_path):
    scene = scene_of(monkeypatch, tmp_path, Scenario(friction="none", theta_g=0.0))
    scene.draw(len(scene.times) - 1)
    raw, average, _, t, phi, phi_bar, alone, _ = scene.phi_lines[0]
    assert average.get_linewidth() >= 3 * raw.get_linewidth()
    assert average.get_zorder() >= raw.get_zorder() and scene.phi_axis.lines.index(average) > scene.phi_axis.lines.index(raw)
    shown = np.isfinite(phi_bar)
    low, high = scene.phi_bar_axis.get_ylim()
    assert low <= np.min(phi_bar[shown]) and np.max(phi_bar[shown]) <= high
    drift = np.ptp(phi_bar[shown])
    assert (high - low) < 2 * drift  # phi-bar fills its panel: its drift is visible
    assert (high - low) < 0.5 * np.ptp(phi)  # a finer scale than the raw phi's
    assert not scene.phi_bar_wait.get_visible()
    scene.draw(0)
    assert scene.phi_bar_wait.get_visible()  # before one cycle there is no phi-bar yet


def test_default_animation_shows_enough_cycles(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(animation_module, "_write", lambda scene, out, fps, dpi: seen.setdefault("scene", scene))
    animate_scenario("paper2022", Scenario(friction="none", theta_g=0.0), tmp_path / "x.gif", frames=4)
    gait = paper_gait(load_layout("paper2022"))
    assert seen["scene"].times[-1] == pytest.approx(animation_module.DEFAULT_CYCLES * gait.period)
    assert animation_module.DEFAULT_CYCLES >= 4


def test_the_loop_arrows_point_along_the_gait():
    layout = load_layout("paper2022")
    gait = paper_gait(layout)
    figure = snapshot(prepare(layout, gait, None, gait.period / 2), 1.0)
    arrows = [text for text in figure.axes[-1].texts if text.get_gid() == "loop direction"]
    assert len(arrows) >= 4
    times = np.linspace(0.0, gait.period, 4001)
    s, s_dot, _ = gait(times)
    for arrow in arrows:
        head, tail = np.array(arrow.xy), np.array(arrow.xyann)
        middle = (head + tail) / 2
        nearest = np.argmin(np.hypot(*(s - middle[:, None])))
        assert np.hypot(*(s[:, nearest] - middle)) < 1e-3  # on the loop
        tangent = s_dot[:, nearest] / np.hypot(*s_dot[:, nearest])
        along = (head - tail) / np.hypot(*(head - tail))
        assert along @ tangent > 0.999  # the way the gait goes, not against it


def test_the_current_shape_is_marked_boldly():
    layout = load_layout("paper2022")
    gait = paper_gait(layout)
    figure = snapshot(prepare(layout, gait, None, gait.period / 2), 0.2 * gait.period)
    scene_point = [line for line in figure.axes[-1].lines if line.get_markersize() >= 12]
    assert len(scene_point) == 1
    assert np.allclose(np.ravel(scene_point[0].get_data()), gait(0.2 * gait.period)[0])


def test_frames_from_the_kept_still_parts_match_a_full_draw(monkeypatch, tmp_path):
    scene = scene_of(monkeypatch, tmp_path, Scenario(friction="none"))
    fast = scene.image(2).astype(int)
    scene.draw(2)
    scene.figure.canvas.draw()
    full = np.array(scene.figure.canvas.buffer_rgba()).astype(int)
    assert fast.shape == full.shape == (520, 960, 4)
    assert np.mean(np.abs(fast - full) > 40) < 0.002  # only where a mass passes behind the mesh
