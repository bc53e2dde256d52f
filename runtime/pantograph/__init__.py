"""Runtime of the Pantograph haptic interface: simulated hardware and its faults.

See docs/models.md#pantograph.

``faults`` holds the fault injection shared by every device (docs/hardware.md#safety); ``hardware``
the
simulated devices of paper P section IV-A, the operator's hand (grasp spring or rigid) and
the hardware description the per-tick EKF's gains come from (docs/hardware.md#pantograph).
"""

from haptic_codegen.runtime.core.faults import (
    Fault,
    FaultKind,
    FaultSchedule,
    Sample,
    SampleStream,
)
from haptic_codegen.runtime.device.hardware.drive import (
    CurrentAmplifier,
    CurrentAmplifierConfig,
    Dac,
    DacConfig,
    Encoder,
    EncoderConfig,
    Motor,
    MotorConfig,
    counts_to_angle,
)
from haptic_codegen.runtime.device.hardware.force_sensor import ForceSensor, ForceSensorConfig
from haptic_codegen.runtime.device.hardware.hand import (
    HAND_MODELS,
    HandConfig,
    HandState,
    HandTrajectory,
    HumanHand,
    Sinusoid,
    Stationary,
    Sweep,
)
from haptic_codegen.runtime.pantograph.hardware.description import PantographHardware

__all__ = [
    "HAND_MODELS",
    "CurrentAmplifier",
    "CurrentAmplifierConfig",
    "Dac",
    "DacConfig",
    "Encoder",
    "EncoderConfig",
    "Fault",
    "FaultKind",
    "FaultSchedule",
    "ForceSensor",
    "ForceSensorConfig",
    "HandConfig",
    "HandState",
    "HandTrajectory",
    "HumanHand",
    "Motor",
    "MotorConfig",
    "PantographHardware",
    "Sample",
    "SampleStream",
    "Sinusoid",
    "Stationary",
    "Sweep",
    "counts_to_angle",
]
