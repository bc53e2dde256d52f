"""The device-generic runtime: any generated device simulated with its hardware (docs/devices.md).

:mod:`.package` loads a package written by ``haptic-codegen codegen ... --dobc`` with its
hardware and workspace; :mod:`.controller` runs its fused DOBC tick; :mod:`.simulation` the
closed loop (reference path with fault injection, and the generated ``_scan``);
:mod:`.experiments` the experiments of paper P for any device (force generation on the clamp,
observer bias in free motion, force feeling, the transparency table, the fault campaign);
:mod:`.cli` the command ``haptic-codegen device``. The simulated parts are in :mod:`.hardware`.
"""
