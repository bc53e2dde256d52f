"""Named vector layouts: one definition in modeling, emitted to generated, used by name.

The runtime and the tests pack and unpack the generated functions' flat vectors through
``haptic_codegen.generated.layouts``; these tests pin that the emitted layouts are the
modeling ones, agree with the name constants of the generated module, and refuse a missing,
unknown or wrongly sized field.
"""

from __future__ import annotations

import numpy as np
import pytest

from haptic_codegen.generated import layouts
from haptic_codegen.generated import pantograph as generated_python
from haptic_codegen.generated.exceptions import ConfigurationError, InputShapeError
from haptic_codegen.modeling.pantograph import layouts as pantograph_layouts
from haptic_codegen.modeling.pantograph.parameters import PARAMETER_NAMES
from haptic_codegen.runtime.pantograph.controller import ControllerConfig, initial_state

EMITTED = {layout.name: layout for layout in (
    layouts.PANTOGRAPH_PARAMETERS, layouts.PANTOGRAPH_CONTROL_STATE,
    layouts.PANTOGRAPH_CONTROL_GAINS, layouts.PANTOGRAPH_PLANT_STATE,
    layouts.PANTOGRAPH_PLANT_ENVIRONMENT, layouts.PANTOGRAPH_LOOP_HARDWARE,
    layouts.PANTOGRAPH_LOOP_STATE)}


@pytest.mark.parametrize("name", sorted(EMITTED))
def test_emitted_layouts_are_the_modeling_ones(name: str) -> None:
    source = next(layout for layout in vars(pantograph_layouts).values()
                  if getattr(layout, "name", None) == name)
    assert EMITTED[name] == source


def test_layouts_agree_with_the_generated_name_constants() -> None:
    parameters = layouts.PANTOGRAPH_PARAMETERS
    assert parameters.names == PARAMETER_NAMES == generated_python.PARAMETER_NAMES
    assert layouts.PANTOGRAPH_CONTROL_GAINS.names == generated_python.CONTROL_GAIN_NAMES
    assert (layouts.PANTOGRAPH_PLANT_ENVIRONMENT.names
            == generated_python.PLANT_ENVIRONMENT_NAMES)
    assert layouts.PANTOGRAPH_LOOP_HARDWARE.names == generated_python.LOOP_HARDWARE_NAMES
    loop = layouts.PANTOGRAPH_LOOP_STATE
    assert loop.field("plant").size == layouts.PANTOGRAPH_PLANT_STATE.size == 8
    assert loop.field("controller").size == layouts.PANTOGRAPH_CONTROL_STATE.size == 16
    assert loop.size == 25 and loop.index("latched") == 24


def test_pack_and_unpack_round_trip_by_name() -> None:
    gains = ControllerConfig(observer_gain_radps=17.0).gains()
    unpacked = layouts.PANTOGRAPH_CONTROL_GAINS.unpack(gains)
    assert unpacked["observer_gain_radps"] == 17.0 and unpacked["control_period_s"] == 1e-3
    np.testing.assert_array_equal(layouts.PANTOGRAPH_CONTROL_GAINS.pack(unpacked), gains)
    state = initial_state(np.array([0.6, 2.5]))
    np.testing.assert_array_equal(
        layouts.PANTOGRAPH_CONTROL_STATE.get(state, "theta_previous"), [0.6, 2.5])
    assert not np.any(layouts.PANTOGRAPH_CONTROL_STATE.get(state, "observer_state"))


def test_a_missing_unknown_or_wrongly_sized_field_is_refused() -> None:
    plant = layouts.PANTOGRAPH_PLANT_STATE
    values = {"theta": [0.6, 2.5], "thetadot": [0.0, 0.0], "hand_position": [0.0, 0.08]}
    with pytest.raises(ConfigurationError, match=r"missing \['hand_velocity'\]"):
        plant.pack(values)
    with pytest.raises(ConfigurationError, match=r"unknown \['hand_speed'\]"):
        plant.pack(values, hand_velocity=[0, 0], hand_speed=1.0)
    with pytest.raises(ConfigurationError, match=r"'pantograph\.plant_state\.theta'.*2 entries"):
        plant.pack(values | {"theta": [0.6], "hand_velocity": [0, 0]})
    with pytest.raises(InputShapeError, match=r"\(7,\), expected \(8,\)"):
        plant.unpack(np.zeros(7))
    with pytest.raises(KeyError, match="fields: theta, thetadot"):
        plant.slice("velocity")
