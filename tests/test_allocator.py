"""The QP thimble-force allocator and its faults.

See docs/models.md#allocator, docs/hardware.md#safety.

The exact reference is DAQP (a dual active-set solver) through qpsolvers, itself checked
against quadprog (Goldfarb-Idnani); both are dev dependencies.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import osqp
import pytest
from scipy.spatial.transform import Rotation

from haptic_codegen.generated.exceptions import (
    ArgumentRangeError,
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.runtime.team.haptics.allocator import (
    Allocation,
    Allocator,
    AllocatorConfig,
    AllocatorError,
    limit_violation,
    naive_clipping,
    scaled_fallback,
    wrench_matrix,
)

pytest.importorskip("daqp")
pytest.importorskip("quadprog")

CONFIG = AllocatorConfig()
#: OSQP through its Python API (the tests of its setup, updates and failures); the default
#: backend for two thimbles is the generated C one (tests/test_allocator_native.py).
OSQP_CONFIG = AllocatorConfig(backend="osqp")
TAN = CONFIG.tan_tilt
F_MAX = CONFIG.f_max_n


# ----------------------------------------------------------------------------- scenarios
def random_geometry(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Uniform random thimble rotations and contact points within +-5 cm of the hand origin."""
    rotations = Rotation.random(n, random_state=rng).as_matrix().reshape(n, 3, 3)
    return rotations, rng.uniform(-0.05, 0.05, (n, 3))


def pinch_geometry(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Thumb and index pads facing each other across a ~6 cm object (paper T's grasp)."""
    facing = Rotation.from_euler("x", [[-90.0], [90.0]], degrees=True)
    wobble = Rotation.from_rotvec(rng.normal(0.0, 0.2, (2, 3)))
    hand = Rotation.from_rotvec(rng.normal(0.0, 0.5, 3))
    points = np.array([[0.0, -0.03, 0.0], [0.0, 0.03, 0.0]]) + rng.normal(0.0, 0.01, (2, 3))
    return (hand * facing * wobble).as_matrix(), points


def slack_desired(rng: np.random.Generator, n: int) -> np.ndarray:
    """Desired forces strictly within the limits."""
    normal = rng.uniform(0.1, F_MAX - 0.1, n)
    shear = rng.uniform(-0.99, 0.99, (n, 2)) * TAN * normal[:, None]
    return np.column_stack([shear, normal])


def binding_desired(rng: np.random.Generator, n: int) -> np.ndarray:
    """Desired forces violating at least one limit (pulling, over f_max or outside the cone)."""
    while True:
        desired = np.column_stack([rng.normal(0.0, 3.0, n), rng.normal(0.0, 3.0, n),
                                   rng.uniform(-2.0, 10.0, n)])
        if limit_violation(desired, F_MAX, TAN) > 0.0:
            return desired


def pinch_desired(rng: np.random.Generator) -> np.ndarray:
    """Grip 0-12 N on both pads (+-20 %) plus shear from the object's weight and inertia."""
    grip = rng.uniform(0.0, 12.0) * rng.uniform(0.8, 1.2, 2)
    return np.column_stack([rng.normal(0.0, 2.5, (2, 2)), grip])


def smooth_sequence(ticks: int = 1000, period_s: float = 1e-3):
    """A moving hand and a grip that crosses f_max and 0, with oscillating shear."""
    facing = Rotation.from_euler("x", [[-90.0], [90.0]], degrees=True)
    for k in range(ticks):
        t = k * period_s
        hand = Rotation.from_rotvec([0.3 * math.sin(math.pi * t), 0.2 * math.sin(0.6 * math.pi * t),
                                     0.1 * t])
        points = np.array([[0.0, -0.03, 0.0], [0.0, 0.03, 0.0]]) + 0.005 * math.sin(2 * math.pi * t)
        grip = 4.0 + 4.0 * math.sin(math.pi * t)
        shear = 3.0 * math.sin(2.6 * math.pi * t)
        desired = np.array([[shear, 1.0, grip], [-shear, 0.5, 0.9 * grip]])
        yield desired, (hand * facing).as_matrix(), points


def net_wrench_error(forces: np.ndarray, desired: np.ndarray, rotations: np.ndarray,
                     points: np.ndarray) -> float:
    """||W(F) - W(F*)|| computed from the definition (not through the allocator)."""
    error = np.zeros(6)
    for f, f_star, r, p in zip(forces, desired, rotations, points, strict=True):
        delta = r @ (f - f_star)
        error += np.concatenate([delta, np.cross(p, delta)])
    return float(np.linalg.norm(error))


def reference(n: int = 2, exact_when_within_limits: bool = True) -> Allocator:
    return Allocator(AllocatorConfig(n_thimbles=n, backend="qpsolvers:daqp",
                                     exact_when_within_limits=exact_when_within_limits))


# ----------------------------------------------------------------------------- building blocks
def test_wrench_matrix_is_the_sum_of_thimble_wrenches() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 2, 4):
        rotations, points = random_geometry(rng, n)
        forces = rng.normal(size=(n, 3))
        expected = sum(np.concatenate([r @ f, np.cross(p, r @ f)])
                       for f, r, p in zip(forces, rotations, points, strict=True))
        # rounding-level agreement of two evaluation orders
        np.testing.assert_allclose(wrench_matrix(rotations, points) @ forces.reshape(-1),
                                   expected, rtol=0, atol=1e-14)


def test_naive_clipping_and_fallback_respect_every_limit() -> None:
    rng = np.random.default_rng(1)
    for _ in range(500):
        desired = rng.normal(0.0, 10.0, (3, 3)) * rng.choice([1e-3, 1.0, 1e6])
        for forces in (naive_clipping(desired, F_MAX, TAN), scaled_fallback(desired, F_MAX, TAN)):
            assert limit_violation(forces, F_MAX, TAN) <= 1e-12 * max(1.0, F_MAX)
    # the fallback keeps the ratios between the fingers: one factor for all forces
    desired = np.array([[1.0, 0.5, 12.0], [0.5, -1.0, 9.0]])
    np.testing.assert_allclose(scaled_fallback(desired, F_MAX, TAN), desired * 0.5, rtol=1e-15)


# ----------------------------------------------------------------------------- slack: closed form
@pytest.mark.parametrize("n", [1, 2, 3])
def test_equals_the_closed_form_when_no_limit_binds(n: int) -> None:
    rng = np.random.default_rng(2)
    allocator = Allocator(AllocatorConfig(n_thimbles=n))
    for _ in range(200):
        desired = slack_desired(rng, n)
        result = allocator.solve(desired, *random_geometry(rng, n))
        # docs/models.md#allocator: <= 1e-9 N (F* itself is the QP's unique minimiser, returned
        # exactly)
        np.testing.assert_allclose(result.forces, desired, rtol=0, atol=1e-9)
        assert (result.status, result.used_fallback, result.net_wrench_error) == ("solved",
                                                                                  False, 0.0)
    # on the boundary (F_z = 0, F_z = f_max, shear on the cone) F* is still feasible
    edge = np.array([[0.0, 0.0, 0.0], [TAN * F_MAX, -TAN * F_MAX, F_MAX]])[:n]
    if n == 3:
        edge = np.vstack([edge, [[0.1 * TAN, 0.0, 0.1]]])
    result = allocator.solve(edge, *random_geometry(rng, n))
    np.testing.assert_array_equal(result.forces, edge)
    assert allocator.closed_form == allocator.solves == 201


def test_the_exact_qp_minimiser_is_the_closed_form_when_slack() -> None:
    """Without the shortcut, the exact active-set solver returns F* itself to 1e-12 N.

    (OSQP alone is only ADMM-accurate there: no constraint is active, so polishing has
    nothing to do and OSQP prints 'Polishing not needed'; the allocator skips the solver.)
    """
    rng = np.random.default_rng(3)
    allocator = reference(exact_when_within_limits=False)
    for _ in range(100):
        desired = slack_desired(rng, 2)
        result = allocator.solve(desired, *random_geometry(rng, 2))
        np.testing.assert_allclose(result.forces, desired, rtol=0, atol=1e-12)
    assert allocator.closed_form == 0


# ----------------------------------------------------------------------------- binding
def test_reference_solvers_agree() -> None:
    rng = np.random.default_rng(4)
    daqp, quadprog = reference(), Allocator(AllocatorConfig(backend="qpsolvers:quadprog"))
    for _ in range(200):
        desired, geometry = binding_desired(rng, 2), random_geometry(rng, 2)
        # two active-set methods (primal-dual vs dual): rounding-level agreement
        np.testing.assert_allclose(daqp.solve(desired, *geometry).forces,
                                   quadprog.solve(desired, *geometry).forces, rtol=0, atol=1e-10)


def test_osqp_tight_agrees_with_the_active_set_reference() -> None:
    rng = np.random.default_rng(5)
    allocator, exact = Allocator(OSQP_CONFIG), reference()
    worst = 0.0
    for _ in range(400):
        desired, geometry = binding_desired(rng, 2), random_geometry(rng, 2)
        result = allocator.solve(desired, *geometry)
        assert result.status == "solved" and not result.used_fallback
        worst = max(worst, float(np.abs(result.forces - exact.solve(desired, *geometry).forces)
                                 .max()))
    # docs/models.md#allocator / brief: <= 1e-7 N with eps 1e-9 + polishing (measured max ~3e-9 N
    # here; the
    # cases whose polishing fails are ADMM-accurate)
    assert worst <= 1e-7, worst
    assert allocator.fallbacks == 0


@pytest.mark.parametrize("n", [1, 3])
def test_osqp_agrees_with_the_reference_for_other_thimble_counts(n: int) -> None:
    rng = np.random.default_rng(6)
    allocator, exact = Allocator(AllocatorConfig(n_thimbles=n)), reference(n)
    for _ in range(200):
        desired, geometry = binding_desired(rng, n), random_geometry(rng, n)
        # 1e-6 N: with 9 variables an unpolished ADMM answer is off by up to ~1e-7 N
        np.testing.assert_allclose(allocator.solve(desired, *geometry).forces,
                                   exact.solve(desired, *geometry).forces, rtol=0, atol=1e-6)


def test_beats_naive_clipping_in_the_pinch_grasp() -> None:
    """Every binding case of the paper's grasp: strictly smaller net-wrench error."""
    rng = np.random.default_rng(7)
    allocator, cases = Allocator(CONFIG), 0
    while cases < 500:
        desired, (rotations, points) = pinch_desired(rng), pinch_geometry(rng)
        if limit_violation(desired, F_MAX, TAN) == 0.0:
            continue
        cases += 1
        result = allocator.solve(desired, rotations, points)
        naive = net_wrench_error(naive_clipping(desired, F_MAX, TAN), desired, rotations, points)
        assert result.net_wrench_error < naive, (cases, result.net_wrench_error, naive)
        np.testing.assert_allclose(
            result.net_wrench_error, net_wrench_error(result.forces, desired, rotations, points),
            rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_beats_naive_clipping_on_random_cases_with_two_exceptions(n: int) -> None:
    """Arbitrary geometry and forces: strictly better, except in two precise situations.

    1. Naive clipping is itself the QP's minimiser (e.g. every finger pulls, F*_z <= 0, so
       both give F = 0; or one thimble, where the clip is the projection): equal errors.
    2. The QP minimises w_d d^2 + lambda e^2 (d = ||F - F*||, e = net-wrench error), not e
       alone: it may accept a slightly larger e for a smaller d. Then J_qp < J_naive and
       d_qp < d_naive, so e_qp^2 - e_naive^2 < (w_d / lambda)(d_naive^2 - d_qp^2). Rare with
       lambda = 10: none among these seeds (1 in 2000 cases of another seed for n = 2,
       +0.06 % in e), never in the pinch grasp; frequent with lambda = 1 (next test).

    With these seeds exception 1 occurs 33 times in 600 for n = 1 and never for n = 2, 3.
    """
    rng = np.random.default_rng(8)
    allocator, tradeoffs, cases = Allocator(AllocatorConfig(n_thimbles=n)), 0, 600
    w_d, lam = CONFIG.distance_weight, CONFIG.wrench_weight
    for _ in range(cases):
        desired, (rotations, points) = binding_desired(rng, n), random_geometry(rng, n)
        result = allocator.solve(desired, rotations, points)
        clipped = naive_clipping(desired, F_MAX, TAN)
        e_naive = net_wrench_error(clipped, desired, rotations, points)
        e_qp = result.net_wrench_error
        d_qp, d_naive = (float(np.linalg.norm(f - desired)) for f in (result.forces, clipped))
        # the objective never loses to the (feasible) naive point; 1e-9 covers OSQP's eps
        assert w_d * d_qp**2 + lam * e_qp**2 <= w_d * d_naive**2 + lam * e_naive**2 + 1e-9
        if e_qp < e_naive:
            continue
        if np.abs(result.forces - clipped).max() <= 1e-7:  # exception 1
            assert e_qp <= e_naive + 1e-7
            continue
        tradeoffs += 1  # exception 2
        assert d_qp < d_naive and e_qp**2 - e_naive**2 <= w_d / lam * (d_naive**2 - d_qp**2) + 1e-9
        assert e_qp <= 1.01 * e_naive
    assert tradeoffs <= 0.01 * cases


def test_the_tradeoff_exception_is_bounded_by_the_objective() -> None:
    """Exception 2 made visible: with lambda = 1 the QP often trades wrench for distance."""
    rng = np.random.default_rng(15)
    w_d, lam = 1.0, 1.0
    allocator, tradeoffs = Allocator(AllocatorConfig(wrench_weight=lam)), 0
    for _ in range(300):
        desired, (rotations, points) = binding_desired(rng, 2), random_geometry(rng, 2)
        result = allocator.solve(desired, rotations, points)
        clipped = naive_clipping(desired, F_MAX, TAN)
        e_naive = net_wrench_error(clipped, desired, rotations, points)
        if result.net_wrench_error >= e_naive and np.abs(result.forces - clipped).max() > 1e-7:
            tradeoffs += 1
            d_qp, d_naive = (float(np.linalg.norm(f - desired)) for f in (result.forces, clipped))
            assert d_qp < d_naive
            assert result.net_wrench_error**2 - e_naive**2 <= w_d / lam * (
                d_naive**2 - d_qp**2) + 1e-9
    assert tradeoffs > 0


# ----------------------------------------------------------------------------- warm start
def test_smooth_sequence_reuses_one_warm_started_setup(monkeypatch: pytest.MonkeyPatch) -> None:
    setups: list[int] = []
    original_setup = osqp.OSQP.setup

    def counting_setup(self: osqp.OSQP, *args: object, **kwargs: object) -> None:
        setups.append(1)
        original_setup(self, *args, **kwargs)

    monkeypatch.setattr(osqp.OSQP, "setup", counting_setup)
    allocator, exact = Allocator(OSQP_CONFIG), reference()
    hessian_updates: list[int] = []
    original_set_hessian = allocator.backend.set_hessian

    def counting_set_hessian(hessian: np.ndarray) -> None:
        hessian_updates.append(1)
        original_set_hessian(hessian)

    monkeypatch.setattr(allocator.backend, "set_hessian", counting_set_hessian)
    qp_ticks = 0
    for desired, rotations, points in smooth_sequence():
        result = allocator.solve(desired, rotations, points)
        assert result.status == "solved" and not result.used_fallback
        assert limit_violation(result.forces, F_MAX, TAN) == 0.0
        if result.iterations:
            qp_ticks += 1
            # the tight-tolerance agreement holds along the warm-started sequence too
            np.testing.assert_allclose(result.forces, exact.solve(desired, rotations, points)
                                       .forces, rtol=0, atol=1e-7)
    assert setups == [1]  # set up once, then only updated
    assert allocator.solves == 1000 and allocator.fallbacks == 0
    assert allocator.status_counts == {"solved": 1000}
    assert qp_ticks + allocator.closed_form == 1000 and qp_ticks > 500  # grip crosses f_max
    # P is sent only when the QP runs after a geometry change (here: every QP tick)
    assert len(hessian_updates) == qp_ticks


def test_a_fixed_geometry_never_updates_p(monkeypatch: pytest.MonkeyPatch) -> None:
    allocator = Allocator(OSQP_CONFIG)
    rng = np.random.default_rng(9)
    rotations, points = pinch_geometry(rng)
    allocator.solve(binding_desired(rng, 2), rotations, points)
    calls: list[int] = []
    monkeypatch.setattr(allocator.backend, "set_hessian", lambda hessian: calls.append(1))
    for _ in range(50):
        allocator.solve(binding_desired(rng, 2), rotations.copy(), points.copy())
    assert calls == []


@pytest.mark.parametrize("backend", ["native", "osqp"])
def test_geometry_changes_match_a_fresh_setup(backend: str) -> None:
    """The pattern fixed at setup (with explicit zeros) serves any later geometry."""
    rng = np.random.default_rng(10)
    config = AllocatorConfig(backend=backend)
    long_lived = Allocator(config)
    for _ in range(30):
        desired, geometry = binding_desired(rng, 2), random_geometry(rng, 2)
        fresh = Allocator(config).solve(desired, *geometry).forces
        # both are polished (or ADMM) solutions of the same QP: tolerance-level agreement
        np.testing.assert_allclose(long_lived.solve(desired, *geometry).forces, fresh,
                                   rtol=0, atol=1e-7)


# ----------------------------------------------------------------------------- faults
@pytest.mark.parametrize("argument", ["desired", "rotations", "contact_points"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_input_raises_naming_the_argument(argument: str, bad: float) -> None:
    allocator = Allocator(CONFIG)
    rotations, points = pinch_geometry(np.random.default_rng(11))
    arguments = {"desired": np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 3.0]]),
                 "rotations": rotations, "contact_points": points}
    arguments[argument] = arguments[argument].copy()
    arguments[argument].flat[1] = bad
    with pytest.raises(NonFiniteInputError, match=f"'{argument}'"):
        allocator.solve(**arguments)
    assert allocator.solves == 0


@pytest.mark.parametrize(("argument", "value"), [
    ("desired", np.zeros(6)), ("desired", np.zeros((3, 3))), ("rotations", np.eye(3)),
    ("contact_points", np.zeros((2, 2))), ("desired", [[0.0, 1.0], [2.0]]),
])
def test_wrong_shape_raises_naming_the_argument(argument: str, value: object) -> None:
    arguments: dict[str, object] = {"desired": np.zeros((2, 3)),
                                    "rotations": np.tile(np.eye(3), (2, 1, 1)),
                                    "contact_points": np.zeros((2, 3)), argument: value}
    with pytest.raises(InputShapeError, match=f"'{argument}'"):
        Allocator(CONFIG).solve(**arguments)  # type: ignore[arg-type]


@pytest.mark.parametrize("matrix", [np.diag([1.0, 1.0, 1.1]), np.diag([1.0, 1.0, -1.0])],
                         ids=["not orthonormal", "reflection"])
def test_a_non_rotation_raises(matrix: np.ndarray) -> None:
    with pytest.raises(ArgumentRangeError, match=r"'rotations'.*proper rotation"):
        Allocator(CONFIG).solve(np.zeros((2, 3)), np.stack([np.eye(3), matrix]), np.zeros((2, 3)))


@pytest.mark.parametrize(("field", "value"), [
    ("n_thimbles", 0), ("n_thimbles", 2.0), ("f_max_n", -1.0), ("f_max_n", math.inf),
    ("tilt_max_deg", 90.0), ("distance_weight", 0.0), ("wrench_weight", -1.0),
    ("eps_abs", -1e-9), ("max_iter", 0), ("backend", "gurobi"), ("backend", "qpsolvers:"),
])
def test_config_rejects_out_of_range_fields(field: str, value: object) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'"):
        AllocatorConfig(**{field: value})  # type: ignore[arg-type]


def test_a_missing_qpsolvers_backend_is_an_allocator_error() -> None:
    with pytest.raises(AllocatorError, match="not installed"):
        Allocator(AllocatorConfig(backend="qpsolvers:no_such_solver"))


def _fake_failure(status: str, x: np.ndarray) -> SimpleNamespace:
    return SimpleNamespace(x=x, y=np.zeros(10), info=SimpleNamespace(
        status=status, status_val=3, iter=17, status_polish=0))


@pytest.mark.parametrize(("status", "x", "counted_as"), [
    ("primal infeasible", np.full(6, np.nan), "primal infeasible"),
    ("solved inaccurate", np.zeros(6), "solved inaccurate"),
    ("solved", np.full(6, np.nan), "invalid solution"),
    ("solved", np.full(6, 50.0), "invalid solution"),  # beyond f_max and the cone
])
def test_a_failed_solve_falls_back_safely_and_is_counted(
    monkeypatch: pytest.MonkeyPatch, status: str, x: np.ndarray, counted_as: str
) -> None:
    allocator = Allocator(OSQP_CONFIG)
    rng = np.random.default_rng(12)
    geometry = pinch_geometry(rng)
    solver = allocator.backend._solver  # type: ignore[attr-defined]
    monkeypatch.setattr(solver, "solve", lambda raise_error=None: _fake_failure(status, x))
    desired = np.array([[4.0, -5.0, 9.0], [0.5, 0.2, -1.0]])
    result = allocator.solve(desired, *geometry)
    assert result.used_fallback and result.status == counted_as and result.iterations == 17
    np.testing.assert_array_equal(result.forces, scaled_fallback(desired, F_MAX, TAN))
    assert limit_violation(result.forces, F_MAX, TAN) == 0.0
    assert (allocator.fallbacks, allocator.status_counts) == (1, {counted_as: 1})
    # recovery: the real solver again, restarted from the fallback's forces
    monkeypatch.undo()
    desired = binding_desired(rng, 2)
    recovered = allocator.solve(desired, *geometry)
    assert recovered.status == "solved" and not recovered.used_fallback
    np.testing.assert_allclose(recovered.forces, reference().solve(desired, *geometry).forces,
                               rtol=0, atol=1e-7)
    assert allocator.status_counts == {counted_as: 1, "solved": 1}


@pytest.mark.parametrize("backend", ["native", "osqp"])
def test_a_real_solver_failure_falls_back_within_limits(backend: str) -> None:
    """One ADMM iteration cannot converge: OSQP reports it, the fallback renders."""
    allocator = Allocator(AllocatorConfig(max_iter=1, backend=backend))
    rng = np.random.default_rng(13)
    for _ in range(20):
        desired = binding_desired(rng, 2) * 5.0
        result = allocator.solve(desired, *random_geometry(rng, 2))
        assert result.used_fallback and result.status == "maximum iterations reached"
        assert limit_violation(result.forces, F_MAX, TAN) == 0.0
    assert allocator.fallbacks == 20 and allocator.status_counts == {
        "maximum iterations reached": 20}


def test_a_qpsolvers_failure_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    import qpsolvers

    allocator = reference()
    monkeypatch.setattr(qpsolvers, "solve_qp", lambda *args, **kwargs: None)
    desired = np.array([[0.0, 0.0, 9.0], [0.0, 0.0, 8.0]])
    result = allocator.solve(desired, *pinch_geometry(np.random.default_rng(14)))
    assert isinstance(result, Allocation) and result.used_fallback and result.status == "failed"
    np.testing.assert_allclose(result.forces[:, 2], [F_MAX, F_MAX * 8.0 / 9.0], rtol=1e-15)
    assert allocator.fallbacks == 1
