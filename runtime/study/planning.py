"""``study calibrate`` and ``study power``: the bodies of the two planning commands.

See docs/experiments.md#calibration and docs/experiments.md#power.

``haptic-codegen study calibrate --bank DIR --out DIR --seed S`` reads a bank of physical
trials (the folder of a ``study run``: its ``campaign.json`` gives the seed, sizes and
population the trials were drawn from, its ``trials.csv`` the trials), fits the measure model
(:mod:`haptic_codegen.runtime.study.measure_model`), calibrates the population
(:func:`haptic_codegen.runtime.study.calibration.calibrate`) and predicts paper T's
statistics; it writes ``DIR/calibration.json``. The same bank and seed give the same file.

``haptic-codegen study power --calibration FILE --measure NAME --effect X
--subjects-per-group 4..30 --out DIR`` runs the power campaign
(:func:`haptic_codegen.runtime.study.power.run_power`) on the calibrated model and writes
``DIR/power.csv``, ``DIR/power.json`` and ``DIR/power.png``.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import asdict
from pathlib import Path

import numpy as np

from haptic_codegen.runtime.campaign import cli as campaign_cli
from haptic_codegen.runtime.campaign.errors import CampaignError
from haptic_codegen.runtime.core.errors import ConfigurationError
from haptic_codegen.runtime.study.calibration import calibrate, predict
from haptic_codegen.runtime.study.measure_model import (
    MeasureModel,
    fit_measure_model,
    match_specs,
)
from haptic_codegen.runtime.study.population import Population
from haptic_codegen.runtime.study.power import run_power, subjects_for_power, write_power
from haptic_codegen.runtime.study.runner import (
    MEASURE_COLUMNS,
    StudyConfig,
    TrialRecord,
    load_trials,
)
from haptic_codegen.runtime.study.synthetic import SubjectPool, build_pool, simulate_study

__all__ = ["ArgumentError", "calibrate_main", "calibrated_population", "power_main",
           "size_range"]

CALIBRATION_FILE = "calibration.json"


class ArgumentError(CampaignError):
    """A planning command's argument that cannot be used (reported as ``--flag: ...``)."""


def size_range(value: str) -> tuple[int, int]:
    """An argparse ``type``: ``A..B`` subjects per group, 2 <= A <= B <= 500."""
    try:
        low, high = (int(part) for part in value.split(".."))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a range A..B of integers "
                                         f"(e.g. 4..30)") from None
    if not 2 <= low <= high <= 500:
        raise argparse.ArgumentTypeError(f"{value} is out of range (expected 2 <= A <= B "
                                         f"<= 500 subjects per group)")
    return low, high


def _bank(folder: Path) -> tuple[StudyConfig, list[TrialRecord]]:
    """The bank's study configuration (from its campaign.json) and its trial records."""
    spec_file = folder / "campaign.json"
    if not spec_file.is_file():
        raise ArgumentError("--bank", f"{folder} holds no campaign.json: give the folder of a "
                                      "`haptic-codegen study run`")
    try:
        parameters = json.loads(spec_file.read_text())["spec"]["parameters"]
    except (ValueError, KeyError, TypeError):
        raise ArgumentError("--bank", f"{spec_file} is not a study's campaign file") from None
    if "population" not in parameters:
        raise ArgumentError("--bank", f"{spec_file} names no population (a study from before "
                                      "the population was stored): run it again")
    config = StudyConfig(subjects=int(parameters["subjects"]), trials=int(parameters["trials"]),
                         seed=int(parameters["seed"]), groups=tuple(parameters["groups"]),
                         population=Population(**parameters["population"]))
    return config, load_trials(folder)


def calibrated_population(path: Path) -> Population:
    """The population of a ``calibration.json``.

    Raises:
        ArgumentError: not a file, or not a calibration (``--calibration``).
    """
    try:
        return Population(**json.loads(path.read_text())["population"])
    except (OSError, ValueError, KeyError, TypeError):
        raise ArgumentError("--calibration", f"{path} is not a calibration.json of `study "
                                             f"calibrate`") from None


def calibrate_main(arguments: argparse.Namespace) -> int:
    """Body of ``study calibrate`` (module docstring); 0 on success."""
    banks = [_bank(Path(folder)) for folder in arguments.bank]
    populations = {json.dumps(asdict(config.population), sort_keys=True) for config, _ in banks}
    if len(populations) > 1:
        raise ArgumentError("--bank", "the banks were drawn from different populations; "
                                      "give banks of one population")
    trials = [item for index, (config, records) in enumerate(banks)
              for item in match_specs(records, config.specs(), f"bank{index}-")]
    records = [record for record, _, _ in trials]
    model = fit_measure_model(trials)
    try:
        result = calibrate(model, banks[0][0].population, seed=arguments.seed,
                           subjects=arguments.pool_subjects)
    except ConfigurationError as error:  # a target the banks' trials cannot reach
        raise ArgumentError("--bank", f"the measure model fitted to these banks cannot reach "
                                      f"paper T's target: {error}") from None
    population = Population(**result["population"])  # type: ignore[arg-type]
    pool = build_pool(model, arguments.pool_subjects, seed=arguments.seed + 1,
                      population=population)
    result["predictions"] = predict(pool, arguments.studies, seed=arguments.seed)
    column = list(MEASURE_COLUMNS.values()).index("max_relative_force_N")
    result["max_force_by_trial_n"] = {  # the learning curves (paper T Fig. 13(a)), expected
        group: np.mean(pool.mean[group][:, :, column], axis=0).round(3).tolist()
        for group in pool.groups}
    result["model"] = model.as_dict()
    result["model_validation"] = model.validation()
    result["bank"] = {"folders": list(arguments.bank), "trials": len(records),
                      "excluded": sum(1 for r in records if r.excluded)}
    result["command"] = " ".join(["haptic-codegen", *arguments.argv])
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / CALIBRATION_FILE
    path.write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(_calibration_table(result))
    print(path)
    return 0


def _calibration_table(result: Mapping[str, object]) -> str:
    lines = ["measure | paper F | model F (median) | paper d | model max d | P(ANOVA sig.)"]
    for measure, entry in result["predictions"].items():  # type: ignore[attr-defined]
        paper, model = entry["paper"], entry["model"]
        lines.append(f"{measure} | {paper['F']:.2f} | {model['F_median']:.2f} | "
                     f"{paper['d']:.2f} | {model['d_max_median']:.2f} | "
                     f"{model['P_anova_significant']:.2f}")
    for name, entry in result["fitted"].items():  # type: ignore[attr-defined]
        lines.append(f"fitted {name}: paper {entry['paper']:.4g}, model {entry['model']:.4g}")
    return "\n".join(lines)


@functools.lru_cache(maxsize=4)
def _pool(calibration: str, digest: str, subjects: int, seed: int) -> SubjectPool:
    """The calibrated subject pool (once per worker process; ``digest`` keys the file)."""
    data = json.loads(Path(calibration).read_text())
    model = MeasureModel.from_dict(data["model"])
    return build_pool(model, subjects, seed=seed, population=Population(**data["population"]))


def _simulator(calibration: str, digest: str, measure: str, effect: float, subjects: int,
               seed: int) -> Callable[[np.random.Generator, int], dict[str, np.ndarray]]:
    pool = _pool(calibration, digest, subjects, seed)
    return lambda rng, n: simulate_study(pool, n, rng, measure, effect)


def power_main(arguments: argparse.Namespace) -> int:
    """Body of ``study power`` (module docstring); 0 on success."""
    campaign_cli.check_arguments(arguments)
    calibration = Path(arguments.calibration)
    if not calibration.is_file():
        raise ArgumentError("--calibration", f"{calibration} is not a file: give the "
                                             f"calibration.json of `study calibrate`")
    text = calibration.read_text()
    digest = hashlib.sha256(text.encode()).hexdigest()
    try:
        json.loads(text)["model"]
    except (ValueError, KeyError):
        raise ArgumentError("--calibration", f"{calibration} is not a calibration.json of "
                                             f"`study calibrate`") from None
    column = MEASURE_COLUMNS[arguments.measure]
    low, high = arguments.subjects_per_group
    sizes = list(range(low, high + 1, arguments.step))
    spec = {"calibration_sha256": digest, "measure": arguments.measure,
            "effect": arguments.effect, "pool_subjects": arguments.pool_subjects}
    simulator = functools.partial(_simulator, str(calibration.resolve()), digest, column,
                                  arguments.effect, arguments.pool_subjects, arguments.seed)
    table = run_power(Path(arguments.out), spec, simulator, sizes, arguments.replicates,
                      block=arguments.block, seed=arguments.seed,
                      executor=lambda: campaign_cli.executor_from(arguments),
                      fresh=arguments.new, show_progress=not arguments.no_progress)
    title = f"{arguments.measure}, effect x {arguments.effect:g} (calibrated model)"
    paths = write_power(table, Path(arguments.out), title)
    needed = subjects_for_power(table)
    print(f"{arguments.measure}: 80 % power of the ANOVA at "
          f"{needed if needed is not None else f'> {high}'} subjects per group")
    for entry in table:
        print(f"n = {entry['subjects']:3d}: P(ANOVA) = {entry['anova']:.3f} "
              f"+- {entry['anova_mc_error']:.3f}")
    print(*paths, sep="\n")
    return 0
