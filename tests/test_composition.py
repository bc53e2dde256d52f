"""Composition: kernels called instead of inlined (docs/architecture.md#composition)."""

from __future__ import annotations

import math
from collections import Counter

import casadi as ca
import numpy as np
import pytest

from haptic_codegen.generated.exceptions import CodegenError
from haptic_codegen.modeling.codegen.c_emitter import emit_c_sources
from haptic_codegen.modeling.codegen.python_emitter import emit_python_module
from haptic_codegen.modeling.composition import (
    call_targets,
    callees,
    function_digest,
    kernel,
    kernel_of,
)
from haptic_codegen.modeling.registry import Port, SystemExport, exported, system


def _square_kernel(name: str = "toy_square") -> ca.Function:
    return kernel_of(name, lambda x: (x * x, ca.sum1(x)), [("x", 3)], ["squares", "total"])


def _toy_system() -> SystemExport:
    """Two exported functions calling one kernel (twice, and through each other)."""
    x = ca.SX.sym("x", 3)
    square = _square_kernel()
    squares, total = square(x)
    twice, _ = square(squares)
    first = exported("toy", "fourth_powers", "x^4.", "test", ((Port("x", (3,), "1", "x"), x),),
                     ((Port("fourth", (3,), "1", "x^4"), twice),
                      (Port("total", (), "1", "sum x"), total)), "none")
    y = ca.SX.sym("y", 3)
    outer = first.casadi_function()(y)
    second = exported("toy", "shifted", "x^4 + sum x + nan.", "test",
                      ((Port("y", (3,), "1", "y"), y),),
                      ((Port("shifted", (3,), "1", "y^4 + sum y"), outer[0] + outer[1]),
                       (Port("special", (2,), "1", "nan and inf"),
                        ca.vertcat(ca.SX(math.nan), ca.SX(math.inf)) * 1.0)), "none")
    return SystemExport(name="toy", summary="Toy.", functions=(first, second), constants={})


def test_the_same_name_and_graph_give_one_kernel_and_two_graphs_are_refused() -> None:
    assert _square_kernel() is _square_kernel()
    other = kernel_of("toy_square", lambda x: (x * x * x, ca.sum1(x)), [("x", 3)],
                      ["squares", "total"])
    assert function_digest(other) != function_digest(_square_kernel())
    y = ca.SX.sym("y", 3)
    both = kernel("toy_both", [("y", y)], [("r", _square_kernel()(y)[0] + other(y)[0])])
    with pytest.raises(CodegenError, match="two different kernels are named 'toy_square'"):
        callees(both)


def test_a_composed_graph_holds_call_nodes_and_each_form_writes_the_kernel_once() -> None:
    toy = _toy_system()
    shifted = toy.function("shifted").casadi_function()
    calls = [k for k in range(shifted.n_instructions()) if shifted.instruction_id(k) == ca.OP_CALL]
    assert len(calls) == 1  # the exported fourth_powers, which calls the kernel twice
    assert [f.name() for f in callees(shifted)] == ["toy_square", "toy_fourth_powers"]
    python = emit_python_module(toy)
    assert python.count("def _k_toy_square(") == 1
    assert python.count("_k_toy_square([") == 2  # both calls, in fourth_powers' kernel
    source = emit_c_sources(toy, "stamp")["toy.c"]
    assert source.count("a0=(a0*a0);") <= 1 and source.count("static int casadi_f") == 3


def test_the_generated_python_of_a_composition_equals_casadi_nan_and_inf_included() -> None:
    toy = _toy_system()
    namespace: dict[str, object] = {"__name__": "toy_generated"}
    exec(compile(emit_python_module(toy), "toy.py", "exec"), namespace)
    value = np.array([0.5, -2.0, 3.0])
    fourth, total = namespace["fourth_powers"](value)  # type: ignore[operator]
    assert np.array_equal(fourth, value**4) and total == value.sum()
    expected = toy.function("shifted").casadi_function()(value)
    assert np.array_equal(np.asarray(expected[0]).ravel(), value**4 + value.sum())
    shifted = toy.function("shifted")
    function = namespace["_k_" + shifted.name]
    flat = function(value.tolist())  # type: ignore[operator]
    assert flat[:3] == (value**4 + value.sum()).tolist()
    assert math.isnan(flat[3]) and flat[4] == math.inf


def test_the_closed_loops_call_their_tick_and_plant_step() -> None:
    pantograph = system("pantograph")
    loop = pantograph.function("closed_loop_tick").casadi_function()
    names = [f.name() for f in callees(loop)]
    assert "pantograph_control_tick" in names and "pantograph_plant_step" in names
    assert "pantograph_task_model" in names and "pantograph_plant_rate" in names
    team_loop = system("team_loop").function("n2_closed_loop_tick").casadi_function()
    calls = Counter(f.name() for f in call_targets(team_loop).values())
    # the tick and the plant's step body, each one kernel that the exported functions call too
    assert calls["team_loop_n2_tick"] == 1 and calls["team_plant_n2_dynamics"] == 2
    # the first plant step takes the tick's arm models: the arm dynamics of the second only
    assert calls["lwr4_flange_dynamics"] == 2
    tick = system("team_loop").function("n2_controller_tick").casadi_function()
    step = system("team_plant").function("n2_step").casadi_function()
    assert [f.name() for f in call_targets(tick).values()] == ["team_loop_n2_tick"]
    assert Counter(f.name() for f in call_targets(step).values()) == Counter(
        {"lwr4_flange_dynamics": 2, "team_plant_n2_dynamics": 1})
