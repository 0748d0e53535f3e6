"""Tests of the Python API of the step planner (Problem 1).

Golden vectors of the planner (derived independently with
an LP, a discretised QP and 40-digit integration). A 1-axis vector is put on
x (or y) with the other axis at rest at 0 in the box [-0.05, 0.05], which adds
nothing: that axis is feasible for every duration and costs no energy.
"""

import math

import numpy as np
import pytest

import rehab

W = 3.3
BOX_X = (-0.10, 0.15)
REST = (0.0, 0.0)
REST_BOX = (-0.05, 0.05)


def on_x(c0, cf, box=BOX_X):
    """(x0, xf, cop_min, cop_max) of a 1-axis problem on x, y at rest."""
    (c, v), (cf_, vf) = c0, cf
    return (c, 0.0, v, 0.0), (cf_, 0.0, vf, 0.0), (box[0], REST_BOX[0]), (box[1], REST_BOX[1])


def on_y(c0, cf, box):
    """(x0, xf, cop_min, cop_max) of a 1-axis problem on y, x at rest."""
    (c, v), (cf_, vf) = c0, cf
    return (0.0, c, 0.0, v), (0.0, cf_, 0.0, vf), (REST_BOX[0], box[0]), (REST_BOX[1], box[1])


TV1 = on_x((-0.05, 0.30), (0.10, 0.30))
TV1_TMIN = 0.3969278868
TV3 = ((-0.05, 0.06, 0.30, -0.12), (0.10, 0.06, 0.30, 0.12), (-0.10, -0.05), (0.15, 0.05))
TV4 = on_x((-0.05, 0.40), (0.05, 0.40))
TV4_SET = [(0.2214641766, 0.4619816128), (0.6435606244, math.inf)]
TV5 = on_x((-0.05, 0.0), (0.05, 0.0))
TV6 = ((0.903, 0.2065, -0.764, -0.0925), (0.1975, -0.122, -0.6925, -0.772), (0.0, 0.0), (1.0, 1.0))
TV6_SET = [(0.8976161147, 1.200704277), (1.452053967, 1.543806112), (3.549901958, math.inf)]
TV7_EMPTY = on_x((0.1, 0.5), (0.12, 0.0))


def plan(problem, target, omega=W, **kw):
    x0, xf, lo, hi = problem
    return rehab.plan_step(x0, xf, target, lo, hi, omega, **kw)


def assert_intervals(got, expected, rel=1e-8, abs_=1e-12):
    assert len(got) == len(expected), got
    for (a, b), (c, d) in zip(got, expected):
        assert a == pytest.approx(c, rel=rel, abs=abs_)
        assert b == pytest.approx(d, rel=rel, abs=abs_)


def assert_segments(got, expected, rel=1e-8):
    assert [k for _, _, k in got] == [k for _, _, k in expected], got
    for (a, b, _), (c, d, _) in zip(got, expected):
        assert a == pytest.approx(c, rel=rel, abs=1e-12)
        assert b == pytest.approx(d, rel=rel, abs=1e-12)


# ---------------------------------------------------------------- golden vectors


def test_tv1_feasible_set_and_energies():
    p = plan(TV1, 0.6)
    assert_intervals(p.feasible_durations, [(TV1_TMIN, math.inf)])
    assert p.duration == 0.6 and p.grants_target and p.target_duration == 0.6
    assert p.energy == pytest.approx(5.051241108e-4, rel=1e-8)
    assert p.methods[0] == "newton"
    assert p.multipliers(0) == pytest.approx((-0.004024345632, 0.06044483418), rel=1e-8)
    assert p.segments(0) == [(0.0, 0.6, "free")]
    u = p.cop(np.array([0.0, 0.3, 0.6]))[:, 0]
    assert u == pytest.approx([0.004321226524, 0.02096453844, 0.05988919585], rel=1e-8)
    assert p.cop(np.array([0.0, 0.3, 0.6]))[:, 1] == pytest.approx([0.0, 0.0, 0.0], abs=1e-15)

    p = plan(TV1, 0.45)
    assert p.energy == pytest.approx(2.341917288e-3, rel=1e-8)
    assert_segments(p.segments(0), [(0.0, 0.4489566333, "free"), (0.4489566333, 0.45, "max")])
    assert p.cop(0.0)[0] == pytest.approx(-0.09221284579, rel=1e-8)

    assert plan(TV1, 1.2).energy == pytest.approx(8.655972942e-4, rel=1e-8)

    p = plan(TV1, 0.1)
    assert p.duration == pytest.approx(TV1_TMIN, abs=1e-9) and not p.grants_target
    assert p.methods[0] == "bang_bang"
    assert p.energy == pytest.approx(6.450078160e-3, rel=1e-8)
    assert_segments(p.segments(0), [(0.0, 0.1984639434, "min"), (0.1984639434, TV1_TMIN, "max")])


def test_tv1_huge_target_is_granted():
    # E = exp(-3.3 * 300) underflows: T = 300 is simply feasible.
    assert plan(TV1, 300.0).duration == 300.0


def test_tv2_on_y():
    p = plan(on_y((0.06, -0.12), (0.06, 0.12), (-0.05, 0.05)), 0.6)
    assert_intervals(p.feasible_durations, [(0.2081682455, math.inf)])
    assert p.multipliers(1) == pytest.approx((0.01352565331, 0.01352565331), rel=1e-8)
    assert p.energy == pytest.approx(8.469116396e-5, rel=1e-8)


def test_tv3_clamp_to_the_shortest_duration():
    p = plan(TV3, 0.3)
    assert p.duration == pytest.approx(0.3969278868, abs=1e-9)
    assert not p.grants_target
    assert_intervals(p.feasible_durations, [(TV1_TMIN, math.inf)])
    assert p.methods == ("bang_bang", "newton")
    assert_segments(p.segments(0), [(0.0, 0.1984639434, "min"), (0.1984639434, TV1_TMIN, "max")])
    assert p.multipliers(1) == pytest.approx((-0.002898261175, -0.002898261175), rel=1e-8)
    assert p.energy == pytest.approx(6.450078160e-3 + 4.159559566e-6, rel=1e-8)
    for target in (0.6, 2.0):
        q = plan(TV3, target)
        assert q.duration == target and q.grants_target


@pytest.mark.parametrize(
    "target, expected",
    [(0.3, 0.3), (0.55, 0.4619816128), (0.56, 0.6435606244), (0.1, 0.2214641766), (5.0, 5.0)],
)
def test_tv4_gap_choices(target, expected):
    p = plan(TV4, target)
    assert_intervals(p.feasible_durations, TV4_SET)
    assert p.duration == pytest.approx(expected, abs=1e-9)
    assert p.grants_target == (target == expected)


def test_tv4_three_segments():
    p = plan(TV4, 0.8)
    assert_segments(
        p.segments(0),
        [(0.0, 0.1212621106, "max"), (0.1212621106, 0.4924233509, "free"), (0.4924233509, 0.8, "min")],
    )
    assert p.energy == pytest.approx(7.830365510e-3, rel=1e-8)


def test_tv5_rest_to_rest():
    p = plan(TV5, 0.7247)
    assert_intervals(p.feasible_durations, [(0.6946762635, math.inf)])
    assert_segments(
        p.segments(0),
        [(0.0, 0.301109888, "min"), (0.301109888, 0.5922339676, "free"), (0.5922339676, 0.7247, "max")],
    )
    assert p.energy == pytest.approx(7.620105270e-3, rel=1e-8)
    assert plan(TV5, 1.5).energy == pytest.approx(3.305792238e-3, rel=1e-8)


@pytest.mark.parametrize("target, expected", [(1.3, 1.200704277), (2.5, 1.543806112), (1.0, 1.0)])
def test_tv6_three_intervals(target, expected):
    p = plan(TV6, target, omega=1.0)
    assert_intervals(p.feasible_durations, TV6_SET)
    assert p.duration == pytest.approx(expected, abs=1e-8)
    assert_intervals(rehab.feasible_durations(*TV6, 1.0), TV6_SET)


def test_tv7_edges():
    rest = on_x((0.02, 0.0), (0.02, 0.0))
    assert_intervals(rehab.feasible_durations(*rest, W), [(0.0, math.inf)])
    still = on_x((0.0, 0.3), (0.0, 0.3))
    assert_intervals(rehab.feasible_durations(*still, W), [(0.0, 0.0), (1.348443938, math.inf)])
    tiny = on_x((0.0, 0.3), (3e-5, 0.3))
    assert_intervals(
        rehab.feasible_durations(*tiny, W),
        [(9.998911273e-5, 1.000108938e-4), (1.347393188, math.inf)],
    )
    assert rehab.feasible_durations(*TV7_EMPTY, W) == []


def test_tv7_empty_set_raises_infeasible_step_error():
    with pytest.raises(rehab.InfeasibleStepError) as info:
        plan(TV7_EMPTY, 0.5)
    err = info.value
    assert isinstance(err, ValueError)
    # The DCM starts beyond the front edge: the violation shrinks as T grows,
    # so the fallback is the longest duration searched: finite, t_min + 50/omega.
    assert math.isfinite(err.least_infeasible_duration)
    assert err.least_infeasible_duration == pytest.approx(50.0 / 3.3, rel=1e-6)
    assert "feasible" in str(err)
    with pytest.raises(rehab.InfeasibleStepError) as info:
        plan(TV7_EMPTY, 0.5, duration_bounds=(1.0, 2.0))
    assert 1.0 <= info.value.least_infeasible_duration <= 2.0


def test_infeasible_step_error_is_a_value_error():
    assert issubclass(rehab.InfeasibleStepError, ValueError)
    assert rehab.InfeasibleStepError.__module__ == "rehab"


# ---------------------------------------------------------------- bounds


def test_duration_bounds_clip_the_target():
    assert plan(TV1, 0.3, duration_bounds=(0.5, 1.0)).duration == 0.5
    p = plan(TV1, 2.0, duration_bounds=(0.5, 1.0))
    assert p.duration == 1.0
    assert_intervals(p.allowed_durations, [(0.5, 1.0)])
    assert_intervals(p.feasible_durations, [(TV1_TMIN, math.inf)])


def test_duration_bounds_inside_a_gap_are_infeasible():
    with pytest.raises(rehab.InfeasibleStepError) as info:
        plan(TV4, 0.5, duration_bounds=(0.47, 0.6))
    assert 0.47 <= info.value.least_infeasible_duration <= 0.6


def test_velocity_bounds():
    lo, hi = plan(TV1, 0.6).velocity_bounds(2.0)
    assert lo == 0.0 and hi == pytest.approx(2.0 / TV1_TMIN, rel=1e-9)
    lo, hi = plan(TV1, 0.6, duration_bounds=(0.5, 1.0)).velocity_bounds(2.0)
    assert (lo, hi) == pytest.approx((2.0, 4.0))


# ---------------------------------------------------------------- evaluation


@pytest.fixture(scope="module")
def tv3_plan():
    return plan(TV3, 0.6)


def test_shapes_of_cop_and_state(tv3_plan):
    p = tv3_plan
    assert p.cop(0.2).shape == (2,) and p.state(0.2).shape == (4,)
    assert p.cop(np.float64(0.2)).shape == (2,)
    assert p.cop(np.array(0.2)).shape == (2,)
    assert p.cop(1).shape == (2,)
    ts = np.linspace(0.0, p.duration, 5)
    assert p.cop(ts).shape == (5, 2) and p.state(ts).shape == (5, 4)
    assert p.cop([0.1, 0.2]).shape == (2, 2)
    grid = np.linspace(0.0, p.duration, 12).reshape(3, 4)
    cop, state = p.cop(grid), p.state(grid)
    assert cop.shape == (3, 4, 2) and state.shape == (3, 4, 4)
    assert cop.dtype == np.float64 and state.dtype == np.float64
    assert p.cop(np.zeros((0,))).shape == (0, 2)
    # Vectorised evaluation agrees with scalar evaluation, element by element
    # (also for a non-contiguous view).
    for i in range(3):
        for j in range(4):
            assert np.array_equal(cop[i, j], p.cop(float(grid[i, j])))
            assert np.array_equal(state[i, j], p.state(float(grid[i, j])))
    assert np.array_equal(p.cop(grid.T), np.transpose(cop, (1, 0, 2)))


def test_times_are_clamped_and_nan_gives_nan(tv3_plan):
    p = tv3_plan
    assert np.array_equal(p.cop(-1.0), p.cop(0.0))
    assert np.array_equal(p.state(10.0), p.state(p.duration))
    out = p.state(np.array([0.1, math.nan]))
    assert np.all(np.isfinite(out[0])) and np.all(np.isnan(out[1]))


@pytest.mark.parametrize(
    "problem, target, omega",
    [(TV1, 0.6, W), (TV1, 0.45, W), (TV3, 0.3, W), (TV3, 1.0, W), (TV4, 0.8, W), (TV5, 0.7247, W), (TV6, 1.3, 1.0)],
)
def test_cop_in_box_and_boundary_conditions(problem, target, omega):
    x0, xf, lo, hi = problem
    p = plan(problem, target, omega=omega)
    ts = np.linspace(0.0, p.duration, 4001)
    cop = p.cop(ts)
    assert np.all(cop >= np.array(lo) - 1e-12) and np.all(cop <= np.array(hi) + 1e-12)
    np.testing.assert_allclose(p.state(p.duration), xf, atol=1e-9)
    np.testing.assert_allclose(p.state(0.0), x0, atol=1e-7)
    # The energy is the integral of |u|^2: Simpson on each segment of each
    # axis (just inside its ends, where the CoP may jump).
    energy = 0.0
    for axis in (0, 1):
        for a, b, _ in p.segments(axis):
            if b - a > 1e-9:
                t = np.linspace(a + 1e-12, b - 1e-12, 401)
                sq = p.cop(t)[:, axis] ** 2
                h = t[1] - t[0]
                energy += h / 3.0 * (sq[0] + sq[-1] + 4.0 * sq[1:-1:2].sum() + 2.0 * sq[2:-1:2].sum())
    assert energy == pytest.approx(p.energy, rel=1e-8)


def test_state_obeys_the_lip_dynamics(tv3_plan):
    # Central differences of x*(t): c' = v and v' = omega^2 (c - u).
    p = tv3_plan
    ts = np.linspace(0.05, p.duration - 0.05, 50)
    h = 1e-5
    d = (p.state(ts + h) - p.state(ts - h)) / (2.0 * h)
    x = p.state(ts)
    np.testing.assert_allclose(d[:, :2], x[:, 2:], atol=1e-8)
    np.testing.assert_allclose(d[:, 2:], W**2 * (x[:, :2] - p.cop(ts)), atol=1e-6)


def test_numpy_and_sequence_inputs_agree():
    x0, xf, lo, hi = TV3
    a = rehab.plan_step(x0, xf, 0.6, lo, hi, W)
    b = rehab.plan_step(np.array(x0), list(xf), np.float64(0.6), np.array(lo), tuple(hi), np.float64(W))
    assert a.energy == b.energy and a.duration == b.duration
    assert rehab.feasible_durations(x0, xf, lo, hi, W) == a.feasible_durations
    with pytest.raises(AttributeError):
        a.duration = 1.0
    assert "StepPlan(duration=0.6" in repr(a)


# ---------------------------------------------------------------- invalid input


def with_field(problem, **changes):
    x0, xf, lo, hi = problem
    args = dict(x0=x0, xf=xf, target_duration=0.6, cop_min=lo, cop_max=hi, omega=W)
    args.update(changes)
    return args


NAN4 = (math.nan, 0.0, 0.3, 0.0)


@pytest.mark.parametrize(
    "changes, field",
    [
        (dict(x0=NAN4), "x0"),
        (dict(x0=(0.0, 0.0, math.inf, 0.0)), "x0"),
        (dict(xf=NAN4), "xf"),
        (dict(omega=0.0), "omega"),
        (dict(omega=-3.3), "omega"),
        (dict(omega=math.nan), "omega"),
        (dict(omega="fast"), "omega"),
        (dict(cop_min=(0.15, -0.05)), "cop_min"),
        (dict(cop_min=(-0.10, 0.06)), "cop_min"),
        (dict(cop_max=(math.nan, 0.05)), "cop_min/cop_max"),
        (dict(x0=(0.0, 0.0, 0.3)), "x0"),
        (dict(x0=(0.0, 0.0, 0.3, 0.0, 0.0)), "x0"),
        (dict(x0=np.zeros((2, 2))), "x0"),
        (dict(x0=0.0), "x0"),
        (dict(x0=("a", "b", "c", "d")), "x0"),
        (dict(xf=[0.0] * 3), "xf"),
        (dict(cop_min=(-0.1, -0.05, 0.0)), "cop_min"),
        (dict(cop_max=(0.15,)), "cop_max"),
        (dict(target_duration=-0.1), "target_duration"),
        (dict(target_duration=math.nan), "target_duration"),
        (dict(duration_bounds=(1.0, 0.5)), "duration_bounds"),
        (dict(duration_bounds=(0.0, 1.0, 2.0)), "duration_bounds"),
        (dict(duration_bounds=(-1.0, 1.0)), "duration_bounds"),
        (dict(x0=(2e3, 0.0, 0.0, 0.0)), "x0"),
    ],
)
def test_invalid_input_names_the_field(changes, field):
    with pytest.raises(ValueError, match=field) as info:
        rehab.plan_step(**with_field(TV1, **changes))
    assert not isinstance(info.value, rehab.InfeasibleStepError)


def test_feasible_durations_validates_too():
    x0, xf, lo, hi = TV1
    with pytest.raises(ValueError, match="x0"):
        rehab.feasible_durations(NAN4, xf, lo, hi, W)
    with pytest.raises(ValueError, match="omega"):
        rehab.feasible_durations(x0, xf, lo, hi, 0.0)


def test_invalid_method_arguments(tv3_plan):
    with pytest.raises(ValueError, match="remaining_length"):
        tv3_plan.velocity_bounds(-1.0)
    with pytest.raises(ValueError, match="remaining_length"):
        tv3_plan.velocity_bounds(math.nan)
    with pytest.raises(ValueError, match="axis"):
        tv3_plan.segments(2)
    with pytest.raises(ValueError, match="axis"):
        tv3_plan.multipliers(-1)
    with pytest.raises(ValueError, match="t must be"):
        tv3_plan.cop("soon")


def test_module_docstring_example():
    import doctest

    result = doctest.testmod(rehab)
    assert result.attempted > 0 and result.failed == 0
