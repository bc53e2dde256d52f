"""The robot team's subtask model: projector identities for N = 2, 3, 4, their
kinematic meaning, Remark 3's inertia coupling, the three forms, and bad input.

See docs/conventions.md#team.
"""

from __future__ import annotations

from functools import cache
from types import ModuleType

import casadi as ca
import numpy as np
import pytest
from helpers import assert_close

import haptic_codegen.generated.team as generated_python
from haptic_codegen.generated.exceptions import (
    ConfigurationError,
    DomainError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.generated.native import team as native
from haptic_codegen.modeling.registry import system
from haptic_codegen.modeling.team.model import cooperative_projection, relative_jacobian
from haptic_codegen.modeling.team.symbols import build_team

TEAM = system("team")
SAMPLES = 20
# Backward-error form ||A B - C|| / (||A|| ||B||) (Frobenius): the projections are built by
# Cholesky solves (backward stable), so the residuals are a few eps; measured maximum over
# N = 2, 3, 4, both inertia kinds and 20 seeds: 1.7e-15 (J_sr P_sr = I, N = 3, general M).
RTOL_PROPERTY = 1e-12
# Same IEEE operations in the same order (Python), or gcc -O2 without -ffast-math (C).
RTOL_FORMS = 1e-12
# Central differences with h = 1e-6 [s]: truncation ~h^2 |x'''| ~ 1e-12, rounding
# ~eps |x| / h ~ 1e-10 relative; 1e-8 leaves a 100x margin.
RTOL_FINITE_DIFFERENCES = 1e-8
STEP = 1e-6

# LWR-like Cartesian inertia of one robot: mass ~10 kg, rotational ~0.2 kg m^2
# (docs/models.md#arms's
# suggested desired inertias), with random symmetric coupling of relative size COUPLING.
MASS, ROTATIONAL, COUPLING = 10.0, 0.2, 0.15


def _scales(robots: int) -> np.ndarray:
    return np.sqrt(np.tile([MASS] * 3 + [ROTATIONAL] * 3, robots))


def _spd_unit(rng: np.random.Generator, size: int, coupling: float) -> np.ndarray:
    """I + symmetric off-diagonal noise, resampled until its eigenvalues are >= 0.3."""
    while True:
        noise = rng.normal(scale=coupling, size=(size, size))
        noise = 0.5 * (noise + noise.T)
        np.fill_diagonal(noise, 0.0)
        candidate = np.eye(size) + noise
        if np.linalg.eigvalsh(candidate).min() >= 0.3:
            return candidate


def lwr_like_inertia(rng: np.random.Generator, robots: int) -> np.ndarray:
    """blockdiag(Lambda_1, ..., Lambda_N), each 6 x 6 SPD with coupled entries [kg | kg m^2]."""
    scale = _scales(1)
    inertia = np.zeros((6 * robots, 6 * robots))
    for i in range(robots):
        block = scale[:, None] * _spd_unit(rng, 6, COUPLING) * scale[None, :]
        inertia[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = block
    return inertia


def general_inertia(rng: np.random.Generator, robots: int) -> np.ndarray:
    """A fully coupled SPD (6N, 6N) inertia with the same scales (eigenvalues 0.3-2.3 x)."""
    q, _ = np.linalg.qr(rng.normal(size=(6 * robots, 6 * robots)))
    unit = q @ np.diag(rng.uniform(0.3, 2.3, 6 * robots)) @ q.T
    scale = _scales(robots)
    inertia = scale[:, None] * unit * scale[None, :]
    return 0.5 * (inertia + inertia.T)


def offsets(rng: np.random.Generator, robots: int) -> np.ndarray:
    """r_i = p_i - p_c of N robots, 0.1-0.6 m from {c} in random directions, (N, 3) [m]."""
    directions = rng.normal(size=(robots, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return directions * rng.uniform(0.1, 0.6, (robots, 1))


def pairs(cooperative: np.ndarray) -> list[np.ndarray]:
    """r_{i,i+1} = r_i - r_{i+1}, N - 1 arrays (3,) [m]."""
    return [cooperative[i] - cooperative[i + 1] for i in range(len(cooperative) - 1)]


INERTIAS = {"block_diagonal": lwr_like_inertia, "general": general_inertia}


@cache
def team_functions(robots: int) -> dict[str, ca.Function]:
    """CasADi Functions of haptic_codegen.modeling.team.model for any N (N = 4 is not exported)."""
    team = build_team(robots)
    m, coop, pair = team.inertia, list(team.cooperative_offsets), list(team.pair_offsets)

    def function(inputs: list[ca.SX], outputs: list[ca.SX]) -> ca.Function:
        return ca.Function("f", inputs, ca.cse([ca.densify(e) for e in outputs]))

    return {
        "J_sr": function(pair, [team.relative_jacobian]),
        "P_sc": function(coop, [team.cooperative_projection]),
        "P_sr": function([m, *pair], [team.relative_projection]),
        "P_sr_unweighted": function(pair, [team.relative_projection_unweighted]),
        "J_sc": function([m, *coop], [team.cooperative_jacobian]),
        "P_s": function([m, *coop], [team.subtask_projection]),
        "P_s_inverse": function([m, *coop], [team.subtask_projection_inverse]),
        "M_c": function([m, *coop], [team.cooperative_inertia]),
        "M_r": function([m, *pair], [team.relative_inertia]),
        "wrenches": function([m, *coop, team.wrench], list(team.subtask_wrenches)),
    }


def evaluate(robots: int, inertia: np.ndarray, cooperative: np.ndarray) -> dict[str, np.ndarray]:
    f = team_functions(robots)
    coop, pair = list(cooperative), pairs(cooperative)
    values = {
        "J_sr": f["J_sr"](*pair), "P_sc": f["P_sc"](*coop), "P_sr": f["P_sr"](inertia, *pair),
        "P_sr_unweighted": f["P_sr_unweighted"](*pair), "J_sc": f["J_sc"](inertia, *coop),
        "P_s": f["P_s"](inertia, *coop), "P_s_inverse": f["P_s_inverse"](inertia, *coop),
        "M_c": f["M_c"](inertia, *coop), "M_r": f["M_r"](inertia, *pair),
    }
    return {name: np.asarray(value.full()) for name, value in values.items()}


def backward_error(left: np.ndarray, right: np.ndarray, expected: np.ndarray) -> float:
    """||left right - expected|| / (||left|| ||right||), Frobenius."""
    residual = np.linalg.norm(left @ right - expected)
    return float(residual / (np.linalg.norm(left) * np.linalg.norm(right)))


def property_residuals(robots: int, kind: str, seed: int) -> dict[str, float]:
    """Backward errors of the four projector identities at one seeded pose and inertia."""
    rng = np.random.default_rng(seed)
    inertia, cooperative = INERTIAS[kind](rng, robots), offsets(rng, robots)
    v = evaluate(robots, inertia, cooperative)
    n, relative = 6 * robots, 6 * (robots - 1)
    return {
        "J_sr P_sc = 0": backward_error(v["J_sr"], v["P_sc"], np.zeros((relative, 6))),
        "P_sc^T M P_sr = 0": backward_error(v["P_sc"].T @ inertia, v["P_sr"],
                                             np.zeros((6, relative))),
        "J_sr P_sr = I": backward_error(v["J_sr"], v["P_sr"], np.eye(relative)),
        "P_s^-1 P_s = I": backward_error(v["P_s_inverse"], v["P_s"], np.eye(n)),
        "P_s P_s^-1 = I": backward_error(v["P_s"], v["P_s_inverse"], np.eye(n)),
    }


@pytest.mark.parametrize("kind", sorted(INERTIAS))
@pytest.mark.parametrize("robots", [2, pytest.param(3, marks=pytest.mark.slow),
                                    pytest.param(4, marks=pytest.mark.slow)])
def test_subtask_projection_properties(robots: int, kind: str) -> None:
    worst: dict[str, float] = {}
    for seed in range(SAMPLES):
        for name, value in property_residuals(robots, kind, seed).items():
            worst[name] = max(worst.get(name, 0.0), value)
    assert all(value <= RTOL_PROPERTY for value in worst.values()), worst


@pytest.mark.parametrize("robots", [2, pytest.param(3, marks=pytest.mark.slow),
                                    pytest.param(4, marks=pytest.mark.slow)])
def test_projections_decouple_the_team_inertia(robots: int) -> None:
    """P_s^T M P_s = blockdiag(M_c, M_r) (paper T eq. 14), and the exported blocks agree with it."""
    for seed in range(SAMPLES):
        rng = np.random.default_rng(100 + seed)
        inertia, cooperative = general_inertia(rng, robots), offsets(rng, robots)
        v = evaluate(robots, inertia, cooperative)
        decoupled = v["P_s"].T @ inertia @ v["P_s"]
        expected = np.zeros_like(decoupled)
        expected[:6, :6], expected[6:, 6:] = v["M_c"], v["M_r"]
        scale = np.linalg.norm(v["P_s"]) ** 2 * np.linalg.norm(inertia)
        assert np.linalg.norm(decoupled - expected) <= RTOL_PROPERTY * scale
        np.testing.assert_array_equal(v["M_c"], v["M_c"].T)  # symmetrised by construction
        np.testing.assert_array_equal(v["M_r"], v["M_r"].T)
        assert np.linalg.eigvalsh(v["M_r"]).min() > 0.0


@pytest.mark.parametrize("robots", [2, pytest.param(3, marks=pytest.mark.slow),
                                    pytest.param(4, marks=pytest.mark.slow)])
def test_subtask_wrenches_are_the_net_and_internal_wrenches(robots: int) -> None:
    """h_c is the net wrench about p_c; [h_c; h_r] = P_s^T h and h = P_s^-T [h_c; h_r]."""
    rng = np.random.default_rng(7)
    for _ in range(SAMPLES):
        inertia, cooperative = lwr_like_inertia(rng, robots), offsets(rng, robots)
        wrench = rng.normal(scale=[10.0] * 3 + [1.0] * 3, size=(robots, 6))
        h = wrench.ravel()
        h_c, h_r = (np.asarray(out.full()).ravel() for out in
                    team_functions(robots)["wrenches"](inertia, *cooperative, h))
        force = wrench[:, :3].sum(axis=0)
        torque = (wrench[:, 3:] + np.cross(cooperative, wrench[:, :3])).sum(axis=0)
        assert_close(h_c, np.concatenate([force, torque]), 1e-13, "net wrench")
        v = evaluate(robots, inertia, cooperative)
        assert_close(np.concatenate([h_c, h_r]), v["P_s"].T @ h, 1e-12, "P_s^T h")
        assert_close(v["P_s_inverse"].T @ np.concatenate([h_c, h_r]), h, 1e-12, "h")


@pytest.mark.parametrize("robots", [2, 3, 4])
def test_a_rigid_cooperative_motion_has_no_relative_twist(robots: int) -> None:
    rng = np.random.default_rng(11)
    for _ in range(SAMPLES):
        cooperative = offsets(rng, robots)
        v_c = rng.normal(size=6)
        f = team_functions(robots)
        v = np.asarray(f["P_sc"](*cooperative).full()) @ v_c
        for i in range(robots):  # each robot moves with {c}: pdot_i = pdot_c + omega_c x r_i
            assert_close(v[6 * i : 6 * i + 3], v_c[:3] + np.cross(v_c[3:], cooperative[i]),
                         1e-15, "rigid")
            np.testing.assert_array_equal(v[6 * i + 3 : 6 * i + 6], v_c[3:])
        jacobian = np.asarray(f["J_sr"](*pairs(cooperative)).full())
        relative = jacobian @ v
        assert np.linalg.norm(relative) <= 1e-12 * np.linalg.norm(jacobian) * np.linalg.norm(v)


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    """Rodrigues: exp(S(axis_angle)), (3, 3)."""
    angle = np.linalg.norm(axis_angle)
    if angle == 0.0:
        return np.eye(3)
    k = axis_angle / angle
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def _vee(skew: np.ndarray) -> np.ndarray:
    return np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0],
                     skew[1, 0] - skew[0, 1]]) / 2.0


@pytest.mark.parametrize("robots", [2, 3, 4])
def test_relative_jacobian_is_the_rate_of_the_pair_offset_and_relative_rotation(
    robots: int,
) -> None:
    """Finite differences along p_i(t) = p_i + t pdot_i, R_i(t) = exp(t S(omega_i)) R_i.

    Block row i of J_sr v is [R_i d/dt(R_i^T (p_i - p_{i+1})); R_{i+1} vee(dR/dt R^T)],
    R = R_{i+1}^T R_i: the pair offset's rate seen from robot i, and the rate of the relative
    rotation. It equals d/dt(p_i - p_{i+1}) only when omega_i = 0 (docs/conventions.md#team: paper T
    eq. 7 is not d/dt(p1 - p2)); the difference is r_{i,i+1} x omega_i.
    """
    rng = np.random.default_rng(13)
    jacobian_function = team_functions(robots)["J_sr"]
    for _ in range(SAMPLES):
        position = rng.uniform(-0.6, 0.6, (robots, 3))
        rotation0 = [_rotation(rng.normal(size=3)) for _ in range(robots)]
        twist = rng.normal(size=(robots, 6))

        def pose(t: float, position: np.ndarray = position, twist: np.ndarray = twist,
                 rotation0: list[np.ndarray] = rotation0) -> tuple[np.ndarray, list[np.ndarray]]:
            return (position + t * twist[:, :3],
                    [_rotation(t * twist[i, 3:]) @ rotation0[i] for i in range(len(twist))])

        (p_plus, r_plus), (p_minus, r_minus) = pose(STEP), pose(-STEP)
        offsets_now = [position[i] - position[i + 1] for i in range(robots - 1)]
        relative = np.asarray(jacobian_function(*offsets_now).full()) @ twist.ravel()
        for i in range(robots - 1):
            seen = [r[i].T @ (p[i] - p[i + 1]) for p, r in ((p_plus, r_plus), (p_minus, r_minus))]
            translational = rotation0[i] @ (seen[0] - seen[1]) / (2 * STEP)
            assert_close(relative[6 * i : 6 * i + 3], translational, RTOL_FINITE_DIFFERENCES,
                         "translational")
            rate = twist[i, :3] - twist[i + 1, :3]  # d/dt(p_i - p_{i+1})
            assert_close(relative[6 * i : 6 * i + 3] - rate,
                         np.cross(offsets_now[i], twist[i, 3:]), 1e-14, "r x omega_i")
            relative_rotation = [r[i + 1].T @ r[i] for r in (r_plus, r_minus)]
            derivative = (relative_rotation[0] - relative_rotation[1]) / (2 * STEP)
            now = rotation0[i + 1].T @ rotation0[i]
            angular = rotation0[i + 1] @ _vee(derivative @ now.T)
            assert_close(relative[6 * i + 3 : 6 * i + 6], angular, RTOL_FINITE_DIFFERENCES,
                         "angular")
        # with the robots i not rotating, the translational part is d/dt(p_i - p_{i+1})
        still = twist.copy()
        still[:, 3:] = 0.0
        relative = np.asarray(jacobian_function(*offsets_now).full()) @ still.ravel()
        np.testing.assert_array_equal(relative.reshape(-1, 6)[:, :3],
                                      still[:-1, :3] - still[1:, :3])


@pytest.mark.parametrize("robots", [2, 3])
def test_subtask_projection_rate_matches_finite_differences(robots: int) -> None:
    """dP_s/dt along M(t) = M + t Mdot, r_i(t) = r_i + t rdot_i (central differences)."""
    prefix = f"n{robots}_"
    projection = TEAM.function(prefix + "subtask_projection").casadi_function()
    rate = TEAM.function(prefix + "subtask_projection_rate").casadi_function()
    rng = np.random.default_rng(17)
    for _ in range(5):
        inertia, cooperative = general_inertia(rng, robots), offsets(rng, robots)
        noise = rng.normal(size=inertia.shape)
        inertia_rate = 0.5 * (noise + noise.T)
        offset_rates = rng.normal(size=cooperative.shape)

        def at(t: float, m: np.ndarray = inertia, r: np.ndarray = cooperative,
               md: np.ndarray = inertia_rate, rd: np.ndarray = offset_rates) -> np.ndarray:
            return np.asarray(projection(m + t * md, *(r + t * rd)).full())

        expected = (at(STEP) - at(-STEP)) / (2 * STEP)
        actual = np.asarray(rate(inertia, *cooperative, inertia_rate, *offset_rates).full())
        assert_close(actual, expected, 1e-7, "dP_s/dt")  # FD of a rational function: 1e-7


# --- Remark 3 ----------------------------------------------------------------------------

def remark3_coupling(half_width: float, seed: int) -> tuple[float, float]:
    """||P_sc^T M P_sr|| / ||M_c|| (spectral norms) for the unweighted and weighted P_sr.

    Two robots grip an object at r_{1,2} = p_1 - p_2 ~ [0, 2 half_width, 0] (each r_i
    perturbed by 2 cm), M = blockdiag of two LWR-like Cartesian inertias (mass 10 kg,
    rotational 0.2 kg m^2, random coupling 15 %), one seeded draw per ``seed``.
    """
    rng = np.random.default_rng(seed)
    inertia = lwr_like_inertia(rng, 2)
    r1 = np.array([0.0, half_width, 0.0]) + rng.normal(scale=0.02, size=3)
    r2 = np.array([0.0, -half_width, 0.0]) + rng.normal(scale=0.02, size=3)
    p_sc = native.n2_cooperative_projection(r1, r2)
    m_c = native.n2_cooperative_inertia(inertia, r1, r2)
    unweighted = native.n2_relative_projection_unweighted(r1 - r2)
    weighted = native.n2_relative_projection(inertia, r1 - r2)
    scale = np.linalg.norm(m_c, 2)
    return (float(np.linalg.norm(p_sc.T @ inertia @ unweighted, 2) / scale),
            float(np.linalg.norm(p_sc.T @ inertia @ weighted, 2) / scale))


def test_remark3_unweighted_projection_couples_the_subtask_inertias() -> None:
    """Remark 3 (M = I in paper T eq. 12) keeps J_sr P_sr = I but leaves P_sc^T M P_sr != 0.

    Measured as the mean over seeds 0-19 of ||P_sc^T M P_sr,unweighted||_2 / ||M_c||_2 with the
    LWR-like inertias of :func:`remark3_coupling`: 11.1 % (9.1-12.9 %) for a 0.4 m grip and
    14.7 % (12.6-16.5 %) for a 0.6 m grip, the ~15 % expected (docs/models.md#team). The coupling
    grows with the grip
    width (7.9 % at 0.2 m, 21.5 % at 1.0 m): the unweighted complement ignores the
    10 kg / 0.2 kg m^2 anisotropy of M, which the lever arms r_i turn into force-torque
    coupling (9.6 % for diagonal blocks at an exact 0.4 m grip). The
    weighted P_sr of paper T eq. 12 leaves rounding only (< 2e-16).
    """
    for half_width, mean, low, high in ((0.2, 0.11065, 0.0912, 0.1293),
                                        (0.3, 0.14681, 0.1263, 0.1649)):
        couplings = np.array([remark3_coupling(half_width, seed) for seed in range(SAMPLES)])
        unweighted, weighted = couplings[:, 0], couplings[:, 1]
        # pinned to 4 digits of the seeded measurement (deterministic up to LAPACK rounding)
        assert unweighted.mean() == pytest.approx(mean, abs=5e-5)
        assert unweighted.min() == pytest.approx(low, abs=5e-4)
        assert unweighted.max() == pytest.approx(high, abs=5e-4)
        assert weighted.max() < 1e-14


# --- the three forms -----------------------------------------------------------------------

def form_arguments(quantity: str, seed: int) -> list[np.ndarray]:
    """Consistent random arguments for an exported team function, by port name."""
    exported = TEAM.function(quantity)
    robots = int(quantity[1])
    rng = np.random.default_rng(seed)
    cooperative = offsets(rng, robots)
    noise = rng.normal(size=(6 * robots, 6 * robots))
    values: dict[str, np.ndarray] = {
        "M": general_inertia(rng, robots), "Mdot": 0.5 * (noise + noise.T),
        "h": rng.normal(size=6 * robots),
    }
    for i in range(robots):
        values[f"r{i + 1}"] = cooperative[i]
        values[f"r{i + 1}dot"] = rng.normal(size=3)
    for i, pair in enumerate(pairs(cooperative)):
        values[f"r{i + 1}{i + 2}"] = pair
    return [values[port.name] for port in exported.inputs]


def test_spec3_signatures() -> None:
    assert native.n2_relative_jacobian(np.zeros(3)).shape == (6, 12)
    assert native.n2_cooperative_projection(np.zeros(3), np.ones(3)).shape == (12, 6)
    assert native.n2_relative_projection(np.eye(12), np.ones(3)).shape == (12, 6)
    assert generated_python.n3_relative_projection(np.eye(18), np.ones(3), np.ones(3)).shape \
        == (18, 12)
    assert len(TEAM.functions) == 22
    for exported in TEAM.functions:
        assert all(port.unit and port.description for port in exported.inputs + exported.outputs)


@pytest.mark.parametrize("quantity", [f.quantity for f in TEAM.functions])
def test_generated_python_and_native_equal_casadi(quantity: str) -> None:
    exported = TEAM.function(quantity)
    function = exported.casadi_function()
    for seed in range(3):
        arguments = form_arguments(quantity, seed)
        expected = function(*arguments)
        expected = expected if isinstance(expected, tuple | list) else [expected]
        from_python = getattr(generated_python, quantity)(*arguments)
        from_native = getattr(native, quantity)(*arguments)
        if len(exported.outputs) == 1:
            from_python, from_native = [from_python], [from_native]
        for port, reference, python, compiled in zip(
            exported.outputs, expected, from_python, from_native, strict=True
        ):
            reference = np.asarray(reference.full()).reshape(port.shape, order="F")
            assert_close(python, reference, RTOL_FORMS, f"python {quantity}")
            assert_close(compiled, reference, RTOL_FORMS, f"native {quantity}")


# --- bad input -----------------------------------------------------------------------------

@pytest.fixture(params=[generated_python, native], ids=["python", "native"])
def module(request: pytest.FixtureRequest) -> ModuleType:
    return request.param  # type: ignore[no-any-return]


def test_wrong_shape_names_the_argument(module: ModuleType) -> None:
    r = np.array([0.0, 0.2, 0.0])
    with pytest.raises(InputShapeError, match=r"'M' has shape \(18, 18\), expected \(12, 12\)"):
        module.n2_relative_projection(np.eye(18), r)
    with pytest.raises(InputShapeError, match=r"'r12' has shape \(6,\), expected \(3,\)"):
        module.n2_relative_jacobian(np.zeros(6))
    with pytest.raises(InputShapeError, match=r"'r2' has shape \(3, 1\)"):
        module.n2_cooperative_projection(r, r.reshape(3, 1))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_input_names_the_argument(module: ModuleType, bad: float) -> None:
    inertia = np.eye(12)
    inertia[3, 4] = bad
    with pytest.raises(NonFiniteInputError, match=r"(?s)'M'.*NaN or inf"):
        module.n2_subtask_projection(inertia, np.zeros(3), np.ones(3))
    with pytest.raises(NonFiniteInputError, match="'r23'"):
        module.n3_relative_jacobian(np.zeros(3), np.array([0.0, bad, 0.0]))


@pytest.mark.parametrize("inertia", [np.zeros((12, 12)), -np.eye(12)], ids=["zero", "negative"])
def test_an_inertia_that_is_not_positive_definite_is_a_domain_error(
    module: ModuleType, inertia: np.ndarray
) -> None:
    with pytest.raises(DomainError, match="symmetric positive definite"):
        module.n2_relative_projection(inertia, np.array([0.0, 0.4, 0.0]))
    with pytest.raises(DomainError, match="symmetric positive definite"):
        module.n2_cooperative_jacobian(inertia, np.zeros(3), np.ones(3))


# The generated Python's output buffers are named _r0, _r1, ...: they never shadow an argument
# named r1, so a DomainError message shows the offsets the caller passed.
@pytest.mark.parametrize("module", [pytest.param(generated_python, id="python"),
                                    pytest.param(native, id="native")])
def test_domain_error_shows_the_offsets_passed(module: ModuleType) -> None:
    r1 = np.array([0.125, 0.25, 0.5])
    with pytest.raises(DomainError, match=r"r1=\[0.125, 0.25, 0.5\]"):
        module.n2_subtask_wrenches(np.zeros((12, 12)), r1, -r1, np.ones(12))


@pytest.mark.parametrize("robots", [1, 0, -3, 2.0, True, "2"])
def test_a_team_needs_an_integer_number_of_at_least_two_robots(robots: object) -> None:
    with pytest.raises(ConfigurationError, match=r"'robots'.*integer >= 2"):
        build_team(robots)  # type: ignore[arg-type]


def test_symbolic_builders_reject_wrong_counts_and_shapes() -> None:
    with pytest.raises(ConfigurationError, match="'robots' = 1"):
        relative_jacobian([])
    with pytest.raises(ConfigurationError, match="'robots' = 1"):
        cooperative_projection([ca.SX.sym("r", 3)])
    with pytest.raises(ConfigurationError, match=r"'offsets\[1\]' = \(2, 1\)"):
        cooperative_projection([ca.SX.sym("r", 3), ca.SX.sym("s", 2)])
    team = build_team(2)
    from haptic_codegen.modeling.team.model import relative_projection

    with pytest.raises(ConfigurationError, match=r"'inertia' = \(6, 6\)"):
        relative_projection(ca.SX.sym("M", 6, 6), team.relative_jacobian)
