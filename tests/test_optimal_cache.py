"""The optimiser's caches: the NLP built once per problem structure (its numbers as Opti
parameters) gives what a freshly built one gives; the Stokes bound kept on disk is the one
computed; the periodic spline of a Sampled gait is scipy's CubicSpline without scipy."""

import dataclasses
import json

import numpy as np
import pytest

from curvedswim import ShapeDynamics, load_layout
from curvedswim.model.numeric import NumericModel
from curvedswim.optimal import GaitProblem, loops, optimize
from curvedswim.optimal import nlp as nlp_module

# the CLI's paper problem: curvedswim optimize paper2022 --objective displacement --v-max 0.3 --a-max 0.3
PAPER_PROBLEM = GaitProblem(v_max=0.3, a_max=0.3)


@pytest.fixture(scope="module")
def paper_numeric():
    return NumericModel(ShapeDynamics(load_layout("paper2022")))


@pytest.fixture
def builds(monkeypatch):
    """The NLPs built (not taken from the cache) while a test runs, starting from an empty cache."""
    built = []
    original = nlp_module.build_periodic_nlp

    def counting(*args, **kwargs):
        nlp = original(*args, **kwargs)
        built.append(nlp)
        return nlp

    monkeypatch.setattr(nlp_module, "build_periodic_nlp", counting)
    monkeypatch.setattr(nlp_module, "_NLPS", {})
    return built


def _fresh(numeric, problem):
    """``problem`` solved by an NLP built for it alone (an empty cache, dropped afterwards)."""
    kept = dict(nlp_module._NLPS)
    nlp_module._NLPS.clear()
    try:
        return optimize(numeric, problem, resimulate=False)
    finally:
        nlp_module._NLPS.clear()
        nlp_module._NLPS.update(kept)


def _same(a, b, tolerance=1e-10):
    assert a.iterations == b.iterations
    assert a.ipopt_status == b.ipopt_status
    assert a.value == pytest.approx(b.value, rel=tolerance, abs=0)
    assert a.displacement == pytest.approx(b.displacement, rel=tolerance, abs=0)
    np.testing.assert_allclose(a.s, b.s, rtol=0, atol=1e-9)


def test_the_cached_nlp_solves_the_paper_problem_as_a_fresh_one(paper_numeric, builds):
    first = optimize(paper_numeric, PAPER_PROBLEM, resimulate=False)
    again = optimize(paper_numeric, PAPER_PROBLEM, resimulate=False)
    assert len(builds) == 1  # the second solve took the first one's NLP
    fresh = _fresh(paper_numeric, PAPER_PROBLEM)
    _same(first, fresh)
    _same(again, fresh)
    assert fresh.ipopt_status == "Solve_Succeeded"
    assert abs(fresh.value - 0.024237988480234) < 1e-12  # today's optimum of the paper problem
    assert fresh.iterations == 33


def test_a_changed_limit_reuses_the_structure_and_finds_the_new_optimum(paper_numeric, builds):
    optimize(paper_numeric, PAPER_PROBLEM, resimulate=False)
    slower = dataclasses.replace(PAPER_PROBLEM, v_max=0.25, a_max=0.2, period=9.0)
    cached = optimize(paper_numeric, slower, resimulate=False)
    assert len(builds) == 1  # new limits and period: the same structure, the same NLP
    fresh = _fresh(paper_numeric, slower)
    _same(cached, fresh)
    assert cached.value < 0.95 * 0.024237988480234  # a different optimum, not the old one
    assert np.max(np.abs(cached.s_dot)) <= 0.25 * (1 + 1e-8)
    assert np.max(np.abs(cached.s_ddot)) <= 0.2 * (1 + 1e-8)


def test_a_different_structure_builds_its_own_nlp(paper_numeric, builds):
    optimize(paper_numeric, dataclasses.replace(PAPER_PROBLEM, intervals=40), resimulate=False)
    per_motor = dataclasses.replace(PAPER_PROBLEM, intervals=40, v_max={"theta_h": 0.2})
    result = optimize(paper_numeric, per_motor, resimulate=False)
    assert len(builds) == 2  # one motor unlimited in v: other constraints, another NLP
    _same(result, _fresh(paper_numeric, per_motor))


def test_the_saved_stokes_bound_and_centre_are_the_computed_ones(paper_numeric, tmp_path, monkeypatch):
    monkeypatch.setenv("CURVEDSWIM_CACHE", str(tmp_path))
    monkeypatch.setattr(loops, "_STOKES_BOUNDS", {})
    functions = loops.height_functions(paper_numeric)
    computed = loops.stokes_bound(paper_numeric, functions)
    (saved,) = tmp_path.glob("numbers/stokes_bound_*.json")
    assert tuple(json.loads(saved.read_text()).values()) == computed
    monkeypatch.setattr(loops, "_STOKES_BOUNDS", {})
    assert loops.stokes_bound(paper_numeric, functions) == computed  # read back, exactly
    saved.write_text('{"positive": "broken"}')  # its tag fails: computed again and rewritten
    monkeypatch.setattr(loops, "_STOKES_BOUNDS", {})
    with pytest.warns(RuntimeWarning, match="does not carry this user's tag"):
        assert loops.stokes_bound(paper_numeric, functions) == computed
    assert tuple(json.loads(saved.read_text()).values()) == computed
    sign = 1 if computed[0] >= -computed[1] else -1  # the region optimize starts in
    centre = loops.region_centre(paper_numeric, functions, sign)  # computed, then saved
    assert len(list(tmp_path.glob("numbers/region_centre_*.json"))) == 1
    np.testing.assert_array_equal(loops.region_centre(paper_numeric, functions, sign), centre)

