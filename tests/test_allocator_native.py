"""The allocator's C backend on OSQP's generated embedded solver (docs/models.md#allocator).

Reference: DAQP (exact dual active set) through qpsolvers, as in tests/test_allocator.py.
The native backend's answers are polished (the equality QP on the active set, KKT-checked),
so they agree with DAQP to rounding: the bound is 1e-9 N.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from test_allocator import (
    F_MAX,
    TAN,
    binding_desired,
    net_wrench_error,
    pinch_desired,
    pinch_geometry,
    random_geometry,
    reference,
    slack_desired,
    smooth_sequence,
)

from haptic_codegen.generated.exceptions import ConfigurationError, StaleBuildError
from haptic_codegen.modeling.codegen.driver import DEFAULT_OUTPUT
from haptic_codegen.modeling.codegen.thimble_qp.files import thimble_qp_files
from haptic_codegen.runtime.team.haptics import qp_native as allocator_native
from haptic_codegen.runtime.team.haptics.allocator import (
    Allocator,
    AllocatorConfig,
    limit_violation,
)
from haptic_codegen.runtime.team.haptics.qp_native import NativeQPBackend

pytest.importorskip("daqp")
ACCURACY_N = 1e-9


def test_the_default_backend_for_two_thimbles_is_the_generated_one() -> None:
    assert isinstance(Allocator().backend, NativeQPBackend)
    assert AllocatorConfig(n_thimbles=3).resolved_backend == "osqp"
    with pytest.raises(ConfigurationError, match=r"'backend'.*n_thimbles = 2"):
        AllocatorConfig(n_thimbles=3, backend="native")


@pytest.mark.parametrize("shortcut", [True, False], ids=["closed form on", "QP on every call"])
def test_agrees_with_the_active_set_reference_on_random_cases(shortcut: bool) -> None:
    """Random geometry, binding, pinch and slack forces: 1e-9 N against DAQP."""
    rng = np.random.default_rng(21)
    native = Allocator(AllocatorConfig(exact_when_within_limits=shortcut))
    exact = reference(exact_when_within_limits=shortcut)
    worst, qp = 0.0, 0
    for case in range(1500):
        desired = (binding_desired(rng, 2), pinch_desired(rng), slack_desired(rng, 2))[case % 3]
        geometry = random_geometry(rng, 2) if case % 2 else pinch_geometry(rng)
        result = native.solve(desired, *geometry)
        assert result.status == "solved" and not result.used_fallback
        assert limit_violation(result.forces, F_MAX, TAN) == 0.0
        worst = max(worst, float(np.abs(result.forces - exact.solve(desired, *geometry).forces)
                                 .max()))
        qp += limit_violation(desired, F_MAX, TAN) > 0.0 or not shortcut
        assert result.net_wrench_error == pytest.approx(
            net_wrench_error(result.forces, desired, *geometry), rel=1e-9, abs=1e-12)
    assert worst <= ACCURACY_N, worst
    assert qp > 900 and native.fallbacks == 0 and native.polish_failures == 0
    assert native.closed_form == (1500 - qp if shortcut else 0)


@pytest.mark.slow
@pytest.mark.parametrize("geometry", ["moving", "fixed"])
def test_agrees_along_the_warm_started_sequence(geometry: str) -> None:
    native, exact = Allocator(), reference()
    sequence = list(smooth_sequence())
    if geometry == "fixed":
        sequence = [(desired, sequence[0][1], sequence[0][2]) for desired, _, _ in sequence]
    binding = 0
    for desired, rotations, points in sequence:
        result = native.solve(desired, rotations, points)
        assert result.status == "solved" and not result.used_fallback
        np.testing.assert_allclose(result.forces, exact.solve(desired, rotations, points).forces,
                                   rtol=0, atol=ACCURACY_N)
        binding += limit_violation(desired, F_MAX, TAN) > 0.0
    assert binding > 500 and native.closed_form == 1000 - binding
    assert native.status_counts == {"solved": 1000}


def test_interleaved_allocators_with_other_settings_stay_independent() -> None:
    """One OSQP workspace, several allocators: each reloads its own P, A, l, u and settings."""
    configs = [AllocatorConfig(), AllocatorConfig(f_max_n=4.0, tilt_max_deg=20.0),
               AllocatorConfig(distance_weight=2.0, wrench_weight=1.0)]
    natives = [Allocator(config) for config in configs]
    exacts = [Allocator(dataclasses.replace(config, backend="qpsolvers:daqp"))
              for config in configs]
    rng = np.random.default_rng(22)
    for case in range(300):
        index = case % 3 if case < 150 else int(rng.integers(3))
        desired, geometry = binding_desired(rng, 2) * 1.5, pinch_geometry(rng)
        np.testing.assert_allclose(natives[index].solve(desired, *geometry).forces,
                                   exacts[index].solve(desired, *geometry).forces,
                                   rtol=0, atol=ACCURACY_N)
    assert all(allocator.fallbacks == 0 for allocator in natives)


def test_without_polishing_the_answer_is_admm_accurate() -> None:
    rng = np.random.default_rng(23)
    native, exact = Allocator(AllocatorConfig(polishing=False)), reference()
    for _ in range(100):
        desired, geometry = binding_desired(rng, 2), random_geometry(rng, 2)
        result = native.solve(desired, *geometry)
        assert result.iterations > 0
        np.testing.assert_allclose(result.forces, exact.solve(desired, *geometry).forces,
                                   rtol=0, atol=1e-6)


def test_net_wrench_uses_the_last_geometry() -> None:
    rng = np.random.default_rng(24)
    native = Allocator()
    rotations, points = random_geometry(rng, 2)
    result = native.solve(binding_desired(rng, 2), rotations, points)
    expected = sum(np.concatenate([r @ f, np.cross(p, r @ f)])
                   for f, r, p in zip(result.forces, rotations, points, strict=True))
    np.testing.assert_allclose(native.net_wrench(result.forces), expected, rtol=0, atol=1e-13)


def test_the_committed_sources_are_osqp_s_fresh_output() -> None:
    """OSQP's code generator, run again, writes the committed files (deterministic)."""
    fresh = thimble_qp_files(DEFAULT_OUTPUT)
    assert len(fresh) > 40
    for path, text in fresh.items():
        assert path.read_text() == text, f"{path}: stale (run `make codegen`)"


def test_an_extension_from_other_sources_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = allocator_native.importlib.import_module

    def fake_import(name: str) -> object:
        if name.endswith("._thimble_qp"):
            return SimpleNamespace(SOURCES="_thimble_qp.c=0123")
        return real_import(name)

    monkeypatch.setattr(allocator_native, "_extension", None)
    monkeypatch.setattr(allocator_native.importlib, "import_module", fake_import)
    with pytest.raises(StaleBuildError, match=r"_thimble_qp\.c"):
        allocator_native.load_thimble_qp()
