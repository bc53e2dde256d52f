"""The ``out=`` of the native functions (issue 22, item 5): the caller's preallocated arrays,
checked once, filled and returned; bit for bit the results of the allocating call; every bad
``out`` refused with the typed :class:`OutputArrayError` naming the entry, the expected shape
and the fix; a user device package has it too."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from haptic_codegen.generated import layouts
from haptic_codegen.generated.exceptions import InputShapeError, OutputArrayError
from haptic_codegen.generated.native import lwr4, pantograph, team

P = pantograph.DEFAULT_PARAMETERS
HOME = np.deg2rad([37.59, 142.41])
GAINS = layouts.PANTOGRAPH_CONTROL_GAINS.pack(
    control_period_s=1e-3, observer_gain_radps=23.0, velocity_cutoff_hz=400.0,
    acceleration_cutoff_hz=40.0, torque_constant_nm_per_a=16.1e-3, current_limit_a=1.5)


def _team_inertia() -> np.ndarray:
    rng = np.random.default_rng(22)
    root = rng.standard_normal((12, 12))
    return root @ root.T + 12.0 * np.eye(12)


TICK_STATE = np.linspace(-0.01, 0.02, layouts.PANTOGRAPH_CONTROL_STATE.size)

# name -> (function, positional arguments); outputs of several shapes, one or many, a scalar.
CALLS: dict[str, tuple[Callable[..., object], tuple[object, ...]]] = {
    "pantograph.task_inertia": (pantograph.task_inertia, (HOME, P)),
    "pantograph.control_tick": (pantograph.control_tick,
                                (HOME, TICK_STATE, np.array([0.05, 0.0]), GAINS, P)),
    "lwr4.mass_matrix": (lwr4.mass_matrix, (np.linspace(0.1, 0.7, 7),)),
    "lwr4.bias_forces": (lwr4.bias_forces, (np.linspace(0.1, 0.7, 7), np.full(7, 0.2))),
    "team.n2_cooperative_inertia": (team.n2_cooperative_inertia,
                                    (_team_inertia(), np.array([0.1, 0.0, 0.05]),
                                     np.array([-0.1, 0.02, 0.0]))),
    "team.n2_subtask_wrenches": (team.n2_subtask_wrenches,
                                 (_team_inertia(), np.array([0.1, 0.0, 0.05]),
                                  np.array([-0.1, 0.02, 0.0]),
                                  np.linspace(-1.0, 1.0, 12))),
}


def _as_tuple(result: object) -> tuple[object, ...]:
    return result if isinstance(result, tuple) else (result,)


def _preallocated(result: object) -> tuple[np.ndarray, ...]:
    """One array per output, of the shape and layout the allocating call returns."""
    return tuple(np.full(np.shape(value), np.nan, order="F")
                 for value in _as_tuple(result))


@pytest.mark.parametrize("name", sorted(CALLS))
def test_out_is_filled_bit_for_bit_and_returned(name: str) -> None:
    function, arguments = CALLS[name]
    expected = _as_tuple(function(*arguments))
    out = _preallocated(function(*arguments))
    for _ in range(2):  # again into the same arrays
        returned = function(*arguments, out=out)
        if len(out) == 1:
            assert returned is out[0]
        else:
            assert returned is out
        for want, got in zip(expected, out, strict=True):
            assert np.asarray(want).tobytes() == got.tobytes(), name
    # None is the allocating call; one output also takes the array itself.
    assert all(np.array_equal(a, b) for a, b in
               zip(_as_tuple(function(*arguments, out=None)), expected, strict=True))
    if len(out) == 1:
        assert function(*arguments, out=out[0]) is out[0]


def test_a_scalar_output_is_a_zero_dimensional_array() -> None:
    function, arguments = CALLS["pantograph.control_tick"]
    expected = function(*arguments)
    assert isinstance(expected, tuple) and isinstance(expected[-1], float)
    out = _preallocated(expected)
    assert out[-1].shape == ()
    function(*arguments, out=out)
    assert float(out[-1]) == expected[-1]


def _bad(function: Callable[..., object], arguments: tuple[object, ...], out: object,
         entry: str, problem: str, *fragments: str) -> None:
    with pytest.raises(OutputArrayError) as caught:
        function(*arguments, out=out)
    error = caught.value
    assert isinstance(error, InputShapeError)
    assert error.argument == entry and error.problem == problem, str(error)
    for fragment in fragments:
        assert fragment in str(error), str(error)


def test_every_bad_out_is_refused_with_the_typed_error() -> None:
    function, arguments = CALLS["pantograph.control_tick"]
    good = _preallocated(function(*arguments))
    shapes = [array.shape for array in good]
    _bad(function, arguments, good[:-1], "out", "count", "has 5 entries", "6 float64")
    _bad(function, arguments, [*good], "out", "count", "is a list")
    _bad(function, arguments, good[0], "out", "count", "is a ndarray")
    _bad(function, arguments, (*good[:2], [0.0, 0.0], *good[3:]), "out[2]", "array",
         "is a list, not a numpy array")
    _bad(function, arguments, (np.empty(3), *good[1:]), "out[0]", "shape",
         "has shape (3,), expected (2,)", "np.empty((2,))")
    _bad(function, arguments, (*good[:5], np.empty(1)), "out[5]", "shape", "expected ()")
    _bad(function, arguments, (good[0].astype(np.float32), *good[1:]), "out[0]", "dtype",
         "float32")
    _bad(function, arguments, (good[0].astype(">f8"), *good[1:]), "out[0]", "dtype")
    strided = np.empty(2 * shapes[1][0])[::2]
    _bad(function, arguments, (good[0], strided, *good[2:]), "out[1]", "layout",
         "not C-contiguous")
    readonly = np.empty(shapes[0])
    readonly.flags.writeable = False
    _bad(function, arguments, (readonly, *good[1:]), "out[0]", "readonly", "read-only")
    theta = np.array(HOME)
    _bad(function, (theta, *arguments[1:]), (theta, *good[1:]), "out[0]", "alias",
         "the input 'theta'")
    _bad(function, arguments, (*good[:3], good[2], *good[4:]), "out[3]", "overlap",
         "shares memory with out[2]")
    shared = np.empty(4)
    _bad(function, arguments, (shared[:2], *good[1:3], shared[1:3], *good[4:]), "out[3]",
         "overlap", "out[0]")


def _views(block: np.ndarray, sizes: list[int], descending: bool) -> list[np.ndarray]:
    """Disjoint consecutive views of ``block``, the first output at its start or its end."""
    starts = np.cumsum([0, *sizes[:-1]])
    if descending:
        starts = block.size - starts - np.array(sizes)
    return [block[start: start + size] for start, size in zip(starts, sizes, strict=True)]


@pytest.mark.parametrize("descending", [False, True])
def test_outputs_in_one_block_in_either_memory_order_are_accepted(descending: bool) -> None:
    # the check's shortcut (outputs following each other in memory) and its pairwise
    # fallback (any other order) accept the same disjoint arrays
    function, arguments = CALLS["pantograph.control_tick"]
    expected = _as_tuple(function(*arguments))
    sizes = [int(np.size(value)) for value in expected]
    block = np.full(sum(sizes), np.nan)
    views = _views(block, sizes, descending)
    out = tuple(view.reshape(np.shape(value)) for view, value in zip(views, expected,
                                                                       strict=True))
    assert function(*arguments, out=out) is out
    for got, value in zip(out, expected, strict=True):
        assert np.array_equal(got, value)
    # an overlap past the shortcut: out[4] on out[2], after the ordered out[0..3]
    _bad(function, arguments, (*out[:4], out[2], out[5]), "out[4]", "overlap", "out[2]")
    # an input between two outputs, inside the outputs' hull but overlapping none of them
    wide = np.full(sum(sizes) + 2, np.nan)
    first, second = wide[0:2], wide[4:20]
    inside = wide[2:4]
    inside[:] = arguments[0]
    rest = tuple(np.full(np.shape(value), np.nan) for value in expected[2:])
    assert function(inside, *arguments[1:], out=(first, second, *rest))[0] is first
    _bad(function, (wide[18:20], *arguments[1:]), (first, second, *rest), "out[1]", "alias",
         "the input 'theta'")


def test_a_matrix_out_must_be_in_fortran_order() -> None:
    function, arguments = CALLS["pantograph.task_inertia"]
    _bad(function, arguments, np.empty((2, 2)), "out[0]", "layout", "Fortran-contiguous",
         "order='F'")
    _bad(function, arguments, np.empty((2, 4), order="F")[:, ::2], "out[0]", "layout")
    _bad(function, arguments, (np.empty((2, 2), order="F"), np.empty(1)), "out", "count",
         "has 2 entries")
    p = np.array(P)
    _bad(function, (HOME, p), p[:4].reshape(2, 2, order="F"), "out[0]", "alias", "'p'")


def test_a_refused_out_is_left_untouched_and_bad_inputs_are_refused_first() -> None:
    function = CALLS["pantograph.task_inertia"][0]
    out = np.full((2, 2), 7.0, order="F")
    with pytest.raises(InputShapeError, match="'theta'"):
        function(np.zeros(3), P, out=out)
    with pytest.raises(TypeError, match="takes 2 arguments"):
        function(HOME, P, out)
    assert (out == 7.0).all()


def test_the_long_calls_take_no_out() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'out'"):
        pantograph.plant_step_repeat(1, *[None] * 6, out=None)  # type: ignore[call-arg]


@pytest.mark.slow
def test_a_user_device_package_has_out(tmp_path: Path) -> None:
    model = tmp_path / "paddle_model.py"
    model.write_text(
        "import numpy as np\n"
        "from haptic_codegen.modeling.devices.model import device_from_dh\n"
        "def paddle():\n"
        "    rod = [0.05, -0.04, 0, 0, 1e-7, 0, 0, 3e-5, 0, 3e-5]\n"
        "    return device_from_dh('paddle', a=[0.08, 0.07], d=[0, 0], alpha=[0, 0],\n"
        "                          inertial=np.array(rod + rod))\n")
    done = subprocess.run([sys.executable, "-m", "haptic_codegen.runtime.cli", "codegen",
                           "--model", "paddle_model:paddle", "--out", "devices"], cwd=tmp_path,
                          capture_output=True, text=True, check=False, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    script = (
        "import sys; sys.path.insert(0, 'devices')\n"
        "import numpy as np, paddle.native as native, paddle.exceptions as exceptions\n"
        "q = np.array([0.3, 0.5])\n"
        "expected = native.mass_matrix(q)\n"
        "out = np.empty((2, 2), order='F')\n"
        "assert native.mass_matrix(q, out=(out,)) is out\n"
        "assert out.tobytes() == expected.tobytes()\n"
        "try:\n    native.mass_matrix(q, out=np.empty((2, 2)))\n"
        "except exceptions.OutputArrayError as error:\n    print('refused', error)\n")
    done = subprocess.run([sys.executable, "-I", "-c", script], cwd=tmp_path,
                          capture_output=True, text=True, check=False, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "refused mass_matrix: out[0] is not Fortran-contiguous" in done.stdout
