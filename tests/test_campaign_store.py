"""The campaign store (issue 13): every way a results folder could mix runs or lie is refused
or repaired, and the study CLI prints ``--flag: message`` with exit status 2 for each."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from campaign_jobs import SYNTHETIC, synthetic_trial

from haptic_codegen.runtime.campaign.errors import (
    DuplicateKeyError,
    ForeignFileError,
    SpecMismatchError,
    StoreLockedError,
)
from haptic_codegen.runtime.campaign.spec import CampaignSpec
from haptic_codegen.runtime.campaign.store import ResultStore, Schema
from haptic_codegen.runtime.cli import main as cli_main
from haptic_codegen.runtime.study.runner import (
    SCHEMA,
    StudyConfig,
    TrialRecord,
    TrialSpec,
    run_trials,
    study_spec,
)
from haptic_codegen.runtime.study.trial import TRIAL_SETTINGS

SMALL = StudyConfig(subjects=2, trials=3, seed=0, jobs=1)


def _run(out: Path, config: StudyConfig = SMALL, **options: object) -> list[TrialRecord]:
    return run_trials(out, config, synthetic_trial, show_progress=False,
                      trial_name=SYNTHETIC, **options)  # type: ignore[arg-type]


def _config(**changes: int) -> StudyConfig:
    fields = {"subjects": SMALL.subjects, "trials": SMALL.trials, "seed": SMALL.seed,
              "jobs": 1} | changes
    return StudyConfig(**fields)


def test_rows_are_lf_csv_with_a_checksum_and_the_spec_is_beside_them(tmp_path: Path) -> None:
    _run(tmp_path)
    data = (tmp_path / "trials.csv").read_bytes()
    assert b"\r" not in data and data.endswith(b"\n")
    header = data.split(b"\n")[0].decode().split(",")
    assert header[:3] == ["group", "subject", "trial"] and header[-1] == "crc32"
    import json

    stored = json.loads((tmp_path / "campaign.json").read_text())
    spec = study_spec(SMALL, SYNTHETIC)
    assert stored["spec_sha256"] == spec.digest
    assert set(stored["spec"]["code"]) == {"package", "manifest_sha256"}
    assert len(stored["spec"]["code"]["manifest_sha256"]) == 64


def test_another_seed_is_refused_naming_the_field_and_new_starts_over(tmp_path: Path) -> None:
    _run(tmp_path)
    before = (tmp_path / "trials.csv").read_bytes()
    with pytest.raises(SpecMismatchError, match=r"parameters\.seed: 0 -> 1") as refusal:
        _run(tmp_path, _config(seed=1))
    assert refusal.value.flag == "--out" and "--new" in str(refusal.value)
    assert (tmp_path / "trials.csv").read_bytes() == before
    fresh = _run(tmp_path, _config(seed=1), fresh=True)
    assert fresh == _run(tmp_path / "clean", _config(seed=1))


def test_fewer_trials_into_a_bigger_study_is_refused(tmp_path: Path) -> None:
    _run(tmp_path)
    with pytest.raises(SpecMismatchError, match=r"parameters\.trials: 3 -> 2"):
        _run(tmp_path, _config(trials=2))


def test_another_code_version_is_refused(tmp_path: Path) -> None:
    schema = Schema((("k", int), ("v", float)), ("k",))
    with ResultStore.open(tmp_path, CampaignSpec("t", {"a": 1}), schema):
        pass
    other = CampaignSpec("t", {"a": 1}, {"package": "9.9", "manifest_sha256": "0" * 64})
    with pytest.raises(SpecMismatchError, match=r"code\.package: .* -> 9\.9"):
        ResultStore.open(tmp_path, other, schema)


_HOLDER = """
import sys, time
from pathlib import Path
from haptic_codegen.runtime.campaign.store import ResultStore
from haptic_codegen.runtime.study.runner import SCHEMA, StudyConfig, study_spec
store = ResultStore.open(Path(sys.argv[1]), study_spec(StudyConfig(subjects=2, trials=3),
                         "campaign_jobs.synthetic_trial"), SCHEMA, "trials.csv")
print("locked", flush=True)
time.sleep(60)
"""


@pytest.mark.slow
def test_a_second_process_is_refused_and_a_killed_holder_leaves_no_stale_lock(
        tmp_path: Path) -> None:
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        with pytest.raises(StoreLockedError, match=f"pid {holder.pid}"):
            _run(tmp_path)
    finally:
        holder.kill()  # SIGKILL: no clean-up runs in the holder
        holder.wait()
    assert len(_run(tmp_path)) == 4 * 2 * 3


def test_a_key_is_never_stored_twice(tmp_path: Path) -> None:
    records = _run(tmp_path)
    lines = (tmp_path / "trials.csv").read_text().splitlines(keepends=True)
    (tmp_path / "trials.csv").write_text("".join([*lines, lines[1], lines[2]]))
    spec = study_spec(SMALL, SYNTHETIC)
    with ResultStore.open(tmp_path, spec, SCHEMA, "trials.csv") as store:
        assert len(store) == len(records)
        assert [reason.split(": ")[1] for reason in store.discarded] == [
            "key ('NF', 0, 0) repeated", "key ('NF', 0, 1) repeated"]
        with pytest.raises(DuplicateKeyError, match=r"\('NF', 0, 0\)"):
            store.append(store.rows()[0])
    assert (tmp_path / "trials.csv").read_text().count("\n") == len(records) + 1


@pytest.mark.parametrize("damage", ["cut inside the last value", "value edited",
                                    "cut inside the checksum"])
def test_a_partial_or_corrupt_row_is_detected_and_run_again(tmp_path: Path,
                                                            damage: str) -> None:
    complete = _run(tmp_path / "complete")
    path = tmp_path / "partial" / "trials.csv"
    _run(path.parent)
    lines = path.read_text().splitlines(keepends=True)
    last = lines[-1]
    if damage == "cut inside the last value":  # 7.22 -> 7.2, the kill mid-write
        cut = last[:last.rindex("7.22") + 3]
    elif damage == "value edited":  # a whole row whose value changed
        cut = last.replace("7.22", "7.2", 1)
    else:
        cut = last[:-4]
    path.write_text("".join(lines[:-1]) + cut)
    calls: list[tuple[str, int, int]] = []

    def counting(spec: TrialSpec) -> TrialRecord:
        calls.append((spec.group, spec.subject, spec.trial))
        return synthetic_trial(spec)

    resumed = run_trials(path.parent, SMALL, counting, show_progress=False, trial_name=SYNTHETIC)
    assert resumed == complete
    assert calls == [("BF", 1, 2)]
    assert path.read_bytes() == (tmp_path / "complete" / "trials.csv").read_bytes()


def test_a_foreign_results_file_is_refused_and_never_overwritten(tmp_path: Path) -> None:
    foreign = b"name,score\r\nalice,3\r\n"
    (tmp_path / "trials.csv").write_bytes(foreign)
    for fresh in (False, True):
        with pytest.raises(ForeignFileError, match=r"without a campaign\.json"):
            _run(tmp_path, fresh=fresh)
    assert (tmp_path / "trials.csv").read_bytes() == foreign
    assert not (tmp_path / "campaign.json").exists()


def test_a_foreign_header_beside_a_campaign_is_refused(tmp_path: Path) -> None:
    _run(tmp_path)
    (tmp_path / "trials.csv").write_text("group,subject,trial,score\nNF,0,0,1\n")
    with pytest.raises(ForeignFileError, match="has the header"):
        _run(tmp_path)
    assert (tmp_path / "trials.csv").read_text().startswith("group,subject,trial,score")


def test_a_foreign_summary_and_an_edited_spec_file_are_refused(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "summary.json").write_text("{}\n")
    with pytest.raises(ForeignFileError, match=r"summary\.json exists without"):
        _run(tmp_path / "a")
    _run(tmp_path / "b")
    spec_file = tmp_path / "b" / "campaign.json"
    spec_file.write_text(spec_file.read_text().replace('"seed": 0', '"seed": 1'))
    with pytest.raises(ForeignFileError, match="was edited"):
        _run(tmp_path / "b", _config(seed=1))
    spec_file.write_text("not json")
    with pytest.raises(ForeignFileError, match="not a campaign description"):
        _run(tmp_path / "b", fresh=True)


def test_spec_differences_list_every_field() -> None:
    old = CampaignSpec("study", {"seed": 0, "trials": 3, "groups": ["NF", "DF"]},
                       {"package": "1", "manifest_sha256": "a"})
    new = CampaignSpec("study", {"seed": 1, "trials": 3, "extra": True},
                       {"package": "1", "manifest_sha256": "b"})
    assert new.differences(old.as_dict()) == [
        "code.manifest_sha256: a -> b", "parameters.extra: (absent) -> true",
        'parameters.groups: ["NF", "DF"] -> (absent)', "parameters.seed: 0 -> 1"]
    assert old.digest != new.digest and old.digest == CampaignSpec(**{
        "kind": "study", "parameters": {"trials": 3, "groups": ("NF", "DF"), "seed": 0},
        "code": {"package": "1", "manifest_sha256": "a"}}).digest


def _real_study_folder(out: Path, seed: int) -> None:
    """A study folder as `study run --seed SEED` leaves it (spec only, no trial yet)."""
    config = StudyConfig(subjects=2, trials=1, seed=seed)
    spec = study_spec(config, "haptic_codegen.runtime.study.trial.run_trial", TRIAL_SETTINGS)
    with ResultStore.open(out, spec, SCHEMA, "trials.csv", ("summary.json",)):
        pass


@pytest.mark.parametrize(("arguments", "flag", "text"), [
    (["--seed", "1"], "--out", "parameters.seed: 0 -> 1"),
    (["--trials", "3"], "--out", "parameters.trials: 1 -> 3"),
    (["--workers", "0"], "--workers", "expected an integer >= 1"),
    (["--jobs", "0"], "--jobs", "expected an integer >= 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "--workers", "not both"),
    (["--scheduler", "127.0.0.1"], "--scheduler", "expected tcp://HOST:PORT"),
    (["--subjects", "1"], "--subjects", "ANOVA"),
])
def test_cli_refusals_name_the_flag_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                               arguments: list[str], flag: str,
                                               text: str) -> None:
    _real_study_folder(tmp_path, seed=0)
    status = cli_main(["study", "run", "--out", str(tmp_path), "--subjects", "2", "--trials",
                       "1", "--no-progress", *arguments])
    error = capsys.readouterr().err
    assert status == 2
    assert error.startswith(f"{flag}: ") and text in error and "Traceback" not in error


def test_cli_refuses_a_foreign_trials_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                          ) -> None:
    (tmp_path / "trials.csv").write_text("a,b\n1,2\n")
    status = cli_main(["study", "run", "--out", str(tmp_path), "--subjects", "2", "--trials",
                       "1", "--no-progress"])
    assert status == 2 and capsys.readouterr().err.startswith("--out: ")
    assert (tmp_path / "trials.csv").read_text() == "a,b\n1,2\n"


@pytest.mark.slow
def test_two_study_processes_on_one_folder_never_duplicate_a_key(tmp_path: Path) -> None:
    """The issue's scenario: two studies started into one folder at once."""
    script = Path(__file__).with_name("campaign_jobs.py")
    environment = os.environ | {"CAMPAIGN_SLEEP_S": "0.02"}
    first = subprocess.Popen([sys.executable, str(script), str(tmp_path), "local"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=environment)
    deadline = time.monotonic() + 30
    while not (tmp_path / "campaign.json").exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    second = subprocess.run([sys.executable, str(script), str(tmp_path), "local"],
                            capture_output=True, text=True, env=environment, timeout=60)
    first.wait(timeout=60)
    assert first.returncode == 0, first.stderr
    if second.returncode != 0:  # refused while the first held the folder
        assert second.returncode == 2 and second.stderr.startswith("--out: ")
        assert "in use by another campaign process" in second.stderr
    lines = (tmp_path / "trials.csv").read_text().splitlines()[1:]
    keys = [tuple(line.split(",")[:3]) for line in lines]
    assert len(keys) == len(set(keys)) == 4 * 3 * 4
