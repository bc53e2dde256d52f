"""The performance measures of one study trial (paper T eqs. 25-28, section V-C).

See docs/experiments.md#paper-t: the sampled signals and their checks (:mod:`.signals`), the
6 Hz Butterworth low-pass (:mod:`.filtering`), the force-based measures (:mod:`.force`), the
kinematic ones (:mod:`.kinematic`) and a trial's measures together (:mod:`.summary`).
"""
