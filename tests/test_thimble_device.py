"""The wearable thimble: servos, link, safety, FSR 400 (paper T Fig. 6).

See docs/models.md#operator, docs/hardware.md#safety.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from haptic_codegen.generated.exceptions import (
    ConfigurationError,
    InputShapeError,
    NonFiniteInputError,
)
from haptic_codegen.generated.native import thimble
from haptic_codegen.runtime.core.faults import Fault, FaultKind, FaultSchedule
from haptic_codegen.runtime.team.haptics.feedback_mapping import FeedbackMapping
from haptic_codegen.runtime.team.haptics.fsr import ForceSensingResistor, FsrConfig
from haptic_codegen.runtime.team.haptics.platform_pose import (
    TILT_MAX,
    platform_push_direction,
    pose_from_push_direction,
    saturate_pose,
)
from haptic_codegen.runtime.team.haptics.thimble import (
    ThimbleDevice,
    ThimbleDeviceConfig,
    ThimbleState,
)
from haptic_codegen.runtime.team.haptics.wireless_link import LinkConfig, WirelessLink

STEP_S = 0.001  # [s] device simulation step (1 kHz)
LOSSLESS = LinkConfig(loss_probability=0.0)


def _run(device: ThimbleDevice, pose: np.ndarray, start_s: float, end_s: float
         ) -> list[ThimbleState]:
    states = []
    for k in range(round(start_s / STEP_S), round(end_s / STEP_S)):
        device.command(k * STEP_S, pose)
        states.append(device.step(k * STEP_S))
    return states


def test_push_direction_and_pose_are_inverse_within_the_tilt_range() -> None:
    rng = np.random.default_rng(31)
    for roll, pitch in rng.uniform(-0.4, 0.4, (50, 2)):
        direction = platform_push_direction(roll, pitch)
        assert float(np.linalg.norm(direction)) == pytest.approx(1.0, rel=1e-15)
        assert math.acos(direction[2]) == pytest.approx(
            math.acos(math.cos(roll) * math.cos(pitch)), abs=1e-12)
        assert pose_from_push_direction(5.0 * direction) == (pytest.approx(roll, abs=1e-14),
                                                            pytest.approx(pitch, abs=1e-14))


def test_push_direction_is_minus_the_platform_normal_in_the_thimble_frame() -> None:
    # {t} = {b} turned by pi about x; the platform pushes along -R z_b (module docstring)
    roll, pitch = 0.2, -0.3
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    rotation = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array(
        [[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    np.testing.assert_allclose(platform_push_direction(roll, pitch),
                               np.diag([1.0, -1.0, -1.0]) @ (-rotation[:, 2]), atol=1e-15)


def test_saturation_brings_the_tilt_to_30_deg_keeping_its_azimuth() -> None:
    pose, saturated = saturate_pose(np.array([0.6, -0.5, 0.012]))
    assert saturated
    before, after = platform_push_direction(0.6, -0.5), platform_push_direction(*pose[:2])
    assert math.acos(after[2]) == pytest.approx(TILT_MAX, rel=1e-12)
    assert math.atan2(after[1], after[0]) == pytest.approx(math.atan2(before[1], before[0]),
                                                           abs=1e-12)
    assert pose[2] == 0.008  # the 8 mm stroke
    inside = np.array([0.1, 0.2, 0.004])
    kept, saturated = saturate_pose(inside)
    assert not saturated and np.array_equal(kept, inside)


def test_servos_respect_the_cable_rate_limit_and_reach_the_command() -> None:
    config = ThimbleDeviceConfig()
    assert config.cable_rate_m_s == pytest.approx(math.radians(300.0) * 0.005)  # 26.18 mm/s
    device = ThimbleDevice(config, WirelessLink(LOSSLESS))
    target = np.array([0.2, -0.15, 0.006])
    states = _run(device, target, 0.0, 0.6)
    lengths = np.array([s.cable_lengths for s in states])
    rates = np.abs(np.diff(lengths, axis=0)) / STEP_S
    assert np.max(rates) <= config.cable_rate_m_s * (1 + 1e-12)
    assert np.max(rates) >= config.cable_rate_m_s * (1 - 1e-12)  # the limit binds
    travel = np.max(np.abs(thimble.cable_lengths(target, thimble.DEFAULT_PARAMETERS)
                           - thimble.cable_lengths(np.zeros(3), thimble.DEFAULT_PARAMETERS)))
    arrived = next(k for k, s in enumerate(states)
                   if np.max(np.abs(s.pose - target)) < 1e-12)
    # the first packet arrives after the 15 ms latency, then the longest cable slews
    expected = 0.015 + travel / config.cable_rate_m_s  # 0.015 + 6.25 mm / 26.18 mm/s
    assert arrived * STEP_S == pytest.approx(expected, abs=STEP_S)
    np.testing.assert_allclose(states[-1].pose, target, atol=1e-12)  # Newton's rounding
    assert states[-1].contact_force_n == pytest.approx(0.006 / 0.002)  # 3 N through k_t


def test_link_loss_returns_the_platform_to_rest_and_is_counted() -> None:
    outage = FaultSchedule([Fault(FaultKind.DROPOUT, 1.0, 1.4)])
    device = ThimbleDevice(link=WirelessLink(LOSSLESS, outage))
    pose = np.array([0.1, 0.05, 0.004])
    states = _run(device, pose, 0.0, 2.0)
    by_time = {round(s.time_s / STEP_S): s for s in states}
    # last packet sent at 0.99 s arrives at 1.005 s; silence > 100 ms from 1.106 s
    lost = [k * STEP_S for k, s in sorted(by_time.items()) if s.link_lost]
    assert lost[0] == pytest.approx(1.106, abs=1e-9)
    assert lost[-1] == pytest.approx(1.414, abs=1e-9)  # first packet after: 1.40 + 15 ms
    assert device.counts["link_loss"] == 1
    np.testing.assert_array_equal(by_time[1200].target_pose, 0.0)
    np.testing.assert_allclose(by_time[1399].pose, 0.0, atol=1e-12)  # at rest in the outage
    assert by_time[1399].contact_force_n == pytest.approx(0.0, abs=1e-12)  # Newton rounding
    np.testing.assert_allclose(states[-1].pose, pose, atol=1e-12)  # resumed
    assert device.link.counts["outage"] == 40


def test_random_packet_loss_and_latency_of_the_link() -> None:
    link: WirelessLink[int] = WirelessLink(LinkConfig(loss_probability=0.1, latency_s=0.012,
                                                      seed=32))
    received = []
    for k in range(50_000):  # 50 s at 1 kHz: 5000 slots at 100 Hz
        link.transmit(k * STEP_S, k)
        packet = link.receive(k * STEP_S)
        if packet is not None:
            received.append(packet)
    assert link.counts["sent"] == 5000
    # binomial std sqrt(5000 x 0.1 x 0.9) = 21 packets: 10 % within 1.5 % is 3.5 std
    assert link.counts["lost"] / 5000 == pytest.approx(0.1, abs=0.015)
    assert link.counts["delivered"] == len(received) == 5000 - link.counts["lost"] - 1
    np.testing.assert_allclose([p.arrival_s - p.sent_s for p in received], 0.012, atol=1e-12)
    assert [p.payload % 10 for p in received[:5]] == [0] * 5  # slots every 10 ms


def test_jitter_reordering_keeps_the_newest_packet() -> None:
    link: WirelessLink[int] = WirelessLink(LinkConfig(rate_hz=1000.0, loss_probability=0.0,
                                                      latency_s=0.005, jitter_s=0.004, seed=3))
    newest = 0
    for k in range(2000):
        link.transmit(k * STEP_S, k)
        packet = link.receive(k * STEP_S)
        if packet is not None:
            assert packet.sequence > newest
            newest = packet.sequence
    assert link.counts["reordered"] > 0
    assert link.counts["delivered"] + link.counts["reordered"] <= 2000


def test_default_feedback_pose_renders_the_desired_thimble_force() -> None:
    grip, weight = 20.0, 9.81 / 2
    wrench = np.array([0.0, -grip, weight, 0, 0, 0, 0.0, grip, weight, 0, 0, 0])
    command = FeedbackMapping().update(wrench, np.array([[0.5, 0.15, 0.3], [0.5, -0.15, 0.3]]),
                                       np.array([[0.3, 0.04, 0.1], [0.3, -0.04, 0.1]]))
    for finger in range(2):
        device = ThimbleDevice(link=WirelessLink(LOSSLESS))
        state = _run(device, command.platform_poses[finger], 0.0, 0.5)[-1]
        # unclamped (tilt 26 deg): the pad spring renders F* exactly, to Newton's rounding
        np.testing.assert_allclose(state.rendered_force, command.thimble_forces[finger],
                                   atol=1e-9)


# ------------------------------------------------------------------------ FSR 400


def test_fsr_dead_band_and_power_law() -> None:
    fsr = ForceSensingResistor()
    assert not fsr.read(0.19).in_contact and fsr.read(0.19).conductance_s == 0.0
    assert fsr.read(0.21).in_contact
    fsr.reset()
    low, high = fsr.read(1.0), fsr.read(2.0)  # both on the loading branch (s = -1)
    assert high.conductance_s / low.conductance_s == pytest.approx(2.0**0.9, rel=1e-12)
    assert low.resistance_ohm == pytest.approx(10e3 / 0.9, rel=1e-12)  # R_ref / (1 - h)


def test_fsr_hysteresis_is_plus_minus_ten_percent() -> None:
    fsr = ForceSensingResistor()
    loading = {round(f, 3): fsr.read(f) for f in np.arange(0.0, 4.0001, 0.05)}
    unloading = {round(f, 3): fsr.read(f) for f in np.arange(4.0, -0.0001, -0.05)}
    nominal = 2.0**0.9 / 10e3  # [S] at 2 N
    assert loading[2.0].conductance_s == pytest.approx(0.9 * nominal, rel=1e-12)
    assert unloading[2.0].conductance_s == pytest.approx(1.1 * nominal, rel=1e-12)
    # the calibrated estimate is off by (1 -+ h)^(1/0.9): -11.1 % loading, +11.2 % unloading
    assert loading[2.0].force_estimate_n == pytest.approx(2.0 * 0.9 ** (1 / 0.9), rel=1e-12)
    assert unloading[2.0].force_estimate_n == pytest.approx(2.0 * 1.1 ** (1 / 0.9), rel=1e-12)
    # the branch switches continuously within 0.2 N of the reversal at 4 N
    assert 0.9 * 3.9**0.9 / 10e3 < unloading[3.9].conductance_s < 1.1 * 3.9**0.9 / 10e3
    assert not unloading[0.15].in_contact


# ------------------------------------------------------------------------ bad input


@pytest.mark.parametrize(("field", "value"), [
    ("geometry", (0.012, 0.01)), ("servo_speed_deg_s", 0.0), ("spool_radius_m", -0.005),
    ("pad_compliance_m_per_n", math.nan), ("link_timeout_s", 0.0),
    ("tilt_max_rad", math.radians(40.0)), ("displacement_range_m", (0.0, 0.01)),
])
def test_bad_device_configuration_is_rejected_naming_the_field(field: str, value: object
                                                               ) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}"):
        ThimbleDeviceConfig(**{field: value})  # type: ignore[arg-type]


@pytest.mark.parametrize(("config", "field", "value"), [
    (LinkConfig, "rate_hz", 0.0), (LinkConfig, "loss_probability", 1.0),
    (LinkConfig, "latency_s", -0.01), (LinkConfig, "seed", 1.5),
    (FsrConfig, "threshold_n", -0.1), (FsrConfig, "exponent", 0.0),
    (FsrConfig, "hysteresis", 1.0), (FsrConfig, "hysteresis_width_n", 0.0),
])
def test_bad_link_and_sensor_configuration_is_rejected(config: type, field: str,
                                                       value: object) -> None:
    with pytest.raises(ConfigurationError, match=f"'{field}'"):
        config(**{field: value})


def test_bad_device_arguments_raise_typed_errors_naming_them() -> None:
    device = ThimbleDevice()
    with pytest.raises(InputShapeError, match="'pose'"):
        device.command(0.0, np.zeros(2))
    with pytest.raises(NonFiniteInputError, match="'pose'"):
        device.command(0.0, np.array([0.0, math.nan, 0.0]))
    with pytest.raises(NonFiniteInputError, match="'time_s'"):
        device.step(math.inf)
    device.step(1.0)
    with pytest.raises(ConfigurationError, match="'time_s'"):
        device.step(0.5)
    with pytest.raises(NonFiniteInputError, match="'force_n'"):
        ForceSensingResistor().read(math.nan)
    with pytest.raises(ConfigurationError, match=r"'faults\[0\]\.kind'"):
        WirelessLink(schedule=FaultSchedule([Fault(FaultKind.NAN, 0.0, 1.0)]))
