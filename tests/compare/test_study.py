"""mulvprl-study: the study file and its mistakes, the seed-major plan with shared trainings, a
run that skips what is done (a fake trainer and flyer, no real training), the arms' table with
the test its pairing calls for, its generated block, and the whole study at a tiny budget."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
import yaml
from fake_runs import write_run
from omegaconf import OmegaConf
from scipy import stats
from shared import TINY_SIZE
from statsmodels.stats.multitest import multipletests

from mulvprl.apps.study import main, parse_args, paths_of
from mulvprl.compare.documents import (
    begin_marker,
    check_documents,
    document_blocks,
    end_marker,
    study_blocks,
    write_documents,
)
from mulvprl.compare.study import (
    Flight,
    StudyPaths,
    SuiteFlyer,
    Training,
    plan_study,
    reusable,
    run_study,
)
from mulvprl.compare.study_file import RECORD_FILE, STUDY_FILE, check_design, load_study
from mulvprl.compare.study_table import (
    ArmFlight,
    compare_arms,
    kept_validation,
    outcome_table,
    stored_arm_flights,
    study_table,
    validation_alarms,
)
from mulvprl.compare.table7 import SuiteRun
from mulvprl.conf import compose
from mulvprl.errors import MulvprlError

REPO = Path(__file__).resolve().parents[2]
ARMS = {
    "A": {"about": "the reference", "train": ["experiment=mulvprl"], "fly": []},
    "B": {"checkpoint_of": "A", "fly": ["controller.recovery.enabled=true"]},
    "C": {"train": ["experiment=mulvprl_categorical"]},
}
KINDS = ("route", "route", "route", "route", "rooms", "rooms", "office", "office", "corridor")
KINDS += ("deadend",)


def study_file(folder: Path, arms: dict | None = None, **changes) -> Path:
    data = {
        "name": "screen",
        "suite": "heldout_small",
        "flight_seeds": [0],
        "seeds": [0, 1, 2],
        "reference": "A",
        "confirmatory": [],
        "arms": ARMS if arms is None else arms,
        **changes,
    }
    path = folder / f"{data['name']}.yaml"
    folder.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    return path


# --- the study file ---------------------------------------------------------------------------


def test_the_screen_of_issue_26_declares_seven_arms_and_no_confirmatory_comparison() -> None:
    study = load_study(REPO / "conf" / "study" / "explore_screen.yaml")
    assert [a.name for a in study.arms] == ["A", "A_prime", "B", "C", "D", "E", "F"]
    assert (study.suite, study.seeds, study.flight_seeds) == ("development", (0, 1, 2), (0,))
    assert study.reference == "A" and study.confirmatory == ()
    assert "data.simulate.expert_tie_break=free_space" in study.arm("A_prime").train
    assert study.arm("C").train[0] == "experiment=mulvprl_categorical"
    assert study.arm("E").train[0] == "experiment=mulvprl_free_space"
    assert {a.name: study.training(a) for a in study.arms} == {
        "A": "A", "A_prime": "A_prime", "B": "A", "C": "C", "D": "C", "E": "E", "F": "E"
    }  # fmt: skip
    paired = [study.paired(study.arm(n)) for n in study.comparisons]
    assert paired == [False, True, False, False, False, False]


def test_the_confirmation_and_the_seal_are_declared_as_issue_26_asks() -> None:
    confirm = load_study(REPO / "conf" / "study" / "explore_confirm.yaml")
    last = load_study(REPO / "conf" / "study" / "explore_last.yaml")
    seal = load_study(REPO / "conf" / "study" / "explore_last_seal.yaml")
    assert confirm.seeds == tuple(range(10)) and confirm.suite == "development"
    assert confirm.metric == seal.metric == "exploration"
    assert confirm.confirmatory == ("N", "B") and confirm.reference == seal.reference == "A"
    assert confirm.arm("N").train == ("experiment=mulvprl_explore",)
    assert confirm.arm("A").train == seal.arm("A").train == ("experiment=mulvprl",)
    assert confirm.paired(confirm.arm("B")) and not confirm.paired(confirm.arm("N"))
    # the seal flies the screen's N_last as the screen defined it
    assert seal.arm("N_last").train == last.arm("N_last").train
    # the seal: the sealed suite, for its decision, at training seeds no earlier study used
    assert seal.suite == "sealed" and seal.decision and seal.confirmatory == ("N_last",)
    assert seal.seeds == tuple(range(10, 20)) and not set(seal.seeds) & set(confirm.seeds)
    assert not seal.paired(seal.arm("N_last"))


def test_the_last_epoch_screen_reuses_the_confirmations_arms_as_they_were_declared() -> None:
    last = load_study(REPO / "conf" / "study" / "explore_last.yaml")
    assert [a.name for a in last.arms if a.reuse == "explore_confirm"] == ["N", "A"]
    assert last.arm("N_last").train == (*last.arm("N").train, "stages.contrastive.monitor=null")
    assert last.reference == "N" and last.confirmatory == () and last.seeds == tuple(range(10))
    # the committed confirmation defines N and A the same way on the same suite: no error
    reusable(last, REPO / "results" / "studies" / last.name, seeds=[0])


@pytest.mark.parametrize(
    ("arms", "changes", "message"),
    [
        (None, {"seed": [0]}, r"screen\.yaml: seed: unknown key \(expected one of name, suite"),
        ({"A": {"train": [], "flys": []}}, {}, r"screen\.yaml: arms\.A\.flys: unknown key"),
        (None, {"suite": "nowhere"}, r"suite: expected one of"),
        (None, {"suite": "sealed"}, r"screen\.yaml: decision: required with suite: sealed"),
        (None, {"suite": "sealed", "decision": " "}, r"decision: required with suite: sealed"),
        (None, {"decision": "final"}, r"decision: only with suite: sealed, whose flights"),
        (None, {"seeds": [0, 0]}, r"seeds: expected a list of distinct seeds"),
        (None, {"reference": "Z"}, r"reference: expected one of the arms \(A, B, C\)"),
        (None, {"confirmatory": ["A"]}, r"confirmatory: 'A': expected an arm compared with A"),
        ({"A": {"train": ["seed=3"]}}, {}, r"arms\.A\.train: 'seed=3': seed is set by the study"),
        ({"A": {"train": [], "fly": ["ckpt=x"]}}, {}, r"arms\.A\.fly: 'ckpt=x': ckpt is set"),
        ({"A": {"train": ["experiment"]}}, {}, r"arms\.A\.train: expected overrides such as"),
        ({"A": {"fly": []}}, {}, r"arms\.A: expected train .* or checkpoint_of"),
        ({"A": {"train": []}, "B": {"checkpoint_of": "Q"}}, {}, r"arms\.B\.checkpoint_of: expec"),
        (
            {"A": {"train": []}, "B": {"checkpoint_of": "A"}, "C": {"checkpoint_of": "B"}},
            {},
            r"arms\.C\.checkpoint_of: B flies another arm's checkpoint",
        ),
    ],
)
def test_a_mistake_in_the_study_file_names_the_file_and_the_key(
    tmp_path: Path, arms: dict | None, changes: dict, message: str
) -> None:
    with pytest.raises(MulvprlError, match=message):
        load_study(study_file(tmp_path, arms, **changes))


def test_a_study_without_a_key_or_with_five_confirmatory_comparisons_is_refused(
    tmp_path: Path,
) -> None:
    path = study_file(tmp_path)
    data = yaml.safe_load(path.read_text())
    del data["confirmatory"]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(MulvprlError, match=r"screen\.yaml: confirmatory: missing"):
        load_study(path)
    arms = {"A": {"train": []}, **{f"X{i}": {"train": [f"seed_{i}=1"]} for i in range(5)}}
    with pytest.raises(MulvprlError, match="at most 4 declared"):
        load_study(study_file(tmp_path, arms, confirmatory=[f"X{i}" for i in range(5)]))


# --- the plan ---------------------------------------------------------------------------------


def test_the_plan_is_seed_major_and_trains_each_distinct_training_once(tmp_path: Path) -> None:
    arms = {**ARMS, "E": {"train": ["experiment=mulvprl"], "fly": ["controller.v_max=0.3"]}}
    study = load_study(study_file(tmp_path, arms))
    steps = plan_study(study, Path("/out"), seeds=[0, 1])
    names = [(type(s).__name__, s.key if isinstance(s, Training) else s.arm, s.seed) for s in steps]
    assert names == [
        (kind, arm, seed)
        for seed in (0, 1)
        for kind, arm in [("Training", "A"), ("Flight", "A"), ("Flight", "B"),
                          ("Training", "C"), ("Flight", "C"), ("Flight", "E")]
    ]  # fmt: skip
    flights = {s.arm: s for s in steps if isinstance(s, Flight) and s.seed == 1}
    # B flies A's checkpoints, E shares A's training: neither trains
    assert flights["B"].run == flights["E"].run == Path("/out/runs/A/seed=1")
    assert flights["B"].folder == Path("/out/flights/B/seed=1")
    assert flights["B"].fly_overrides() == [
        "suite=heldout_small", "flight_seeds=[0]", "controller.recovery.enabled=true"
    ]  # fmt: skip
    (train,) = [s for s in steps if isinstance(s, Training) and (s.key, s.seed) == ("C", 1)]
    assert train.command()[1:] == [
        "-m", "mulvprl.apps.train", "seed=1", "experiment=mulvprl_categorical", "report=false",
        "hydra.run.dir=/out/runs/C/seed=1",
    ]  # fmt: skip
    assert study.paired(study.arm("E")) and not study.paired(study.arm("C"))


def test_a_sealed_study_flies_each_flight_for_its_decision_into_the_ledger(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    path = study_file(tmp_path, suite="sealed", decision="final: C vs A", seeds=[10, 11])
    study = load_study(path)
    assert study.decision == "final: C vs A"
    flights = [s for s in plan_study(study, tmp_path / "out") if isinstance(s, Flight)]
    assert [f.decision for f in flights][:3] == [
        "final: C vs A (study screen, arm A, seed 10)",
        "final: C vs A (study screen, arm B, seed 10)",
        "final: C vs A (study screen, arm C, seed 10)",
    ]
    # the flyer hands the decision and the checkout's ledger to the suite flight
    job = flights[1]
    FakeTrainer()(Training("A", 10, (), job.run), lambda: None)
    seen = {}

    def run_suite(choice, suite, seeds, options, folder, streams, decision, ledger):
        seen.update(suite=suite, decision=decision, ledger=ledger, ckpt=choice.ckpt)
        seen["recovery"] = options.controller.recovery.enabled

    monkeypatch.setattr("mulvprl.compare.protocol.run_suite", run_suite)
    monkeypatch.setattr("mulvprl.control.runs.checkpoint_config", lambda ckpt: {})
    assert SuiteFlyer(compose, 1)(job) is None
    assert seen == {
        "suite": "sealed",
        "decision": "final: C vs A (study screen, arm B, seed 10)",
        "ledger": tmp_path / "results" / "ledger.jsonl",
        "ckpt": str(job.run / "head" / "best.ckpt"),
        "recovery": True,
    }


# --- running it, resumably --------------------------------------------------------------------

# (arm, training seed) -> flights that succeeded, of the 10 of KINDS
SUCCESSES = {
    ("A", 0): 6, ("A", 1): 7, ("A", 2): 5,
    ("B", 0): 8, ("B", 1): 7, ("B", 2): 9,
    ("C", 0): 3, ("C", 1): 5, ("C", 2): 4,
}  # fmt: skip


class FakeTrainer:
    """Writes a finished run folder (no training); counts its calls."""

    def __init__(self) -> None:
        self.trained: list[tuple[str, int]] = []

    def __call__(self, job: Training, tick) -> bool:
        self.trained.append((job.key, job.seed))
        system = "mulvprl_categorical" if job.key == "C" else "mulvprl"
        ckpt = str(job.folder / "head" / "best.ckpt")
        metrics = {"system": system, "data": "sim", "seed": job.seed, "checkpoints": {"head": ckpt}}
        write_run(job.folder, system, "sim", job.seed, metrics)
        tick()
        return True


class FakeFlyer:
    """Writes a suite run of SUCCESSES[arm, seed] successes; `fail`: the arms it cannot fly."""

    def __init__(self, fail: tuple[str, ...] = ()) -> None:
        self.flown: list[tuple[str, int]] = []
        self.fail = fail

    def __call__(self, job: Flight) -> str | None:
        if job.arm in self.fail:
            return "the flyer broke"
        self.flown.append((job.arm, job.seed))
        write_flight(
            job.folder, job.arm, job.seed, str(job.run / "head" / "best.ckpt"), job.overrides
        )
        return None


def write_flight(folder: Path, arm: str, seed: int, ckpt: str, settings=()) -> None:
    k = SUCCESSES.get((arm, seed), 5)
    rows = []
    for i, kind in enumerate(KINDS):
        scoring = "arrival" if kind in ("route", "corridor") else "exploration"
        won = "reached_end" if scoring == "arrival" else "explored"
        outcome = won if i < k else ("collision" if i == len(KINDS) - 1 else "trapped")
        rows.append({"world": f"{kind}{i}", "kind": kind, "scoring": scoring, "seed": 0,
                     "outcome": outcome, "path_length_m": 10.0,
                     "collisions": int(outcome == "collision")})  # fmt: skip
    folder.mkdir(parents=True)
    manifest = {
        "hash": "0123456789abcdef",
        "ckpt": ckpt,
        "flight_seeds": [0],
        "fly": list(settings),
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    (folder / "flights.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    metrics = {"system": "mulvprl", "seed": seed, "suite/spl": k / 20}
    (folder / "metrics.json").write_text(json.dumps(metrics))


def checkout(root: Path) -> tuple[Path, StudyPaths]:
    study = study_file(root / "conf" / "study")
    (root / "results").mkdir()
    paths = StudyPaths(
        root / "outputs" / "studies" / "screen",
        root / "results" / "studies" / "screen",
        root / "docs" / "experiments" / "screen.md",
    )
    return study, paths


def test_a_rerun_skips_every_done_step_and_a_failed_one_runs_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    path, paths = checkout(tmp_path)
    study = load_study(path)
    trainer, flyer = FakeTrainer(), FakeFlyer(fail=("C",))
    with pytest.raises(MulvprlError, match=r"3 step\(s\) failed: fly C seed 0: the flyer broke"):
        run_study(study, paths, "mulvprl-study screen.yaml", 1, trainer, flyer)
    assert trainer.trained == [("A", 0), ("C", 0), ("A", 1), ("C", 1), ("A", 2), ("C", 2)]
    assert flyer.flown == [("A", 0), ("B", 0), ("A", 1), ("B", 1), ("A", 2), ("B", 2)]
    # the next session flies only what failed, and trains nothing (a session is its start and
    # command: these start within a second)
    trainer, flyer = FakeTrainer(), FakeFlyer()
    run_study(study, paths, "mulvprl-study screen.yaml --threads 1", 1, trainer, flyer)
    assert trainer.trained == [] and flyer.flown == [("C", 0), ("C", 1), ("C", 2)]
    record = json.loads((paths.store / RECORD_FILE).read_text())
    assert [(s["trained"], s["flown"]) for s in record["sessions"]] == [(True, 6), (False, 3)]
    assert all(s["cpu"] and s["torch"] and s["commit"] for s in record["sessions"])
    stored = paths.store / "training" / "A" / "runs" / "mulvprl" / "seed=1"
    assert (
        json.loads((stored / "provenance.json").read_text())["session"]
        == (record["sessions"][0]["start"])
    )
    assert (paths.store / "flights" / "B" / "seed=2" / "flights.jsonl").is_file()
    assert (paths.store / STUDY_FILE).read_text() == path.read_text()
    assert "in 2 session(s), 1 thread(s) per job, one job at a time." in study_table(paths.store)
    # a session on another machine, OUT empty: the store says what is done
    fresh = StudyPaths(tmp_path / "elsewhere", paths.store, paths.doc)
    trainer, flyer = FakeTrainer(), FakeFlyer()
    run_study(
        study,
        fresh,
        "mulvprl-study screen.yaml --seeds 0 1 2 3",
        1,
        trainer,
        flyer,
        seeds=[0, 1, 2, 3],
    )
    assert trainer.trained == [("A", 3), ("C", 3)]
    assert flyer.flown == [("A", 3), ("B", 3), ("C", 3)]


class InterruptingFlyer(FakeFlyer):
    """Flies `before` flights, then the session is killed (a KeyboardInterrupt)."""

    def __init__(self, before: int) -> None:
        super().__init__()
        self.before = before

    def __call__(self, job: Flight) -> str | None:
        if len(self.flown) == self.before:
            raise KeyboardInterrupt
        return super().__call__(job)


def test_an_interrupted_session_has_stored_what_it_finished(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    path, paths = checkout(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        run_study(load_study(path), paths, "mulvprl-study", 1, FakeTrainer(), InterruptingFlyer(3))
    stored = sorted(p.parent.relative_to(paths.store) for p in paths.store.rglob("metrics.json"))
    # seed 1's A finished training before its flight was cut off
    assert [str(p) for p in stored] == [
        "flights/A/seed=0", "flights/B/seed=0", "flights/C/seed=0",
        "training/A/runs/mulvprl/seed=0", "training/A/runs/mulvprl/seed=1",
        "training/C/runs/mulvprl_categorical/seed=0",
    ]  # fmt: skip
    # on a machine where OUT is gone, the next session starts where the store stops
    trainer, flyer = FakeTrainer(), FakeFlyer()
    fresh = StudyPaths(tmp_path / "elsewhere", paths.store, paths.doc)
    run_study(load_study(path), fresh, "mulvprl-study", 1, trainer, flyer, seeds=[0, 1])
    assert flyer.flown == [("A", 1), ("B", 1), ("C", 1)]
    assert trainer.trained == [("A", 1), ("C", 1)]


def test_an_arm_changed_after_its_results_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    path, paths = checkout(tmp_path)
    run_study(load_study(path), paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer(), seeds=[0])
    arms = {**ARMS, "B": {"checkpoint_of": "A", "fly": ["controller.v_max=0.3"]}}
    changed = load_study(study_file(tmp_path / "conf" / "study", arms))
    with pytest.raises(MulvprlError, match=r"screen\.yaml: arms\.B differs from .*study\.yaml"):
        run_study(changed, paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer())
    grown = load_study(study_file(tmp_path / "conf" / "study", {**ARMS, "E": {"train": ["x=1"]}}))
    run_study(grown, paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer(), seeds=[0])  # new arm


def test_a_training_whose_overrides_now_compose_another_config_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    study = load_study(study_file(tmp_path / "conf" / "study", {"A": ARMS["A"], "B": ARMS["B"]}))
    paths = checkout(tmp_path)[1]
    run_study(study, paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer(), seeds=[0])
    stored = paths.store / "training" / "A" / "runs" / "mulvprl" / "seed=0" / ".hydra"
    trained = compose("train", ["seed=0", "experiment=mulvprl", "report=false"])
    trained.system = "${system_name:${hydra:runtime.choices.experiment}}"  # as the app saves it
    OmegaConf.save(trained, stored / "config.yaml")
    trainer = FakeTrainer()
    run_study(study, paths, "mulvprl-study", 1, trainer, FakeFlyer(), [1], compose=compose)
    assert trainer.trained == [("A", 1)]  # the same overrides, the same training
    # as if experiment=mulvprl's stage-I monitor had been another when seed 0 trained
    trained.stages.contrastive.monitor = "val/other"
    OmegaConf.save(trained, stored / "config.yaml")
    trainer = FakeTrainer()
    with pytest.raises(
        MulvprlError,
        match=r"screen\.yaml: arms\.A: .*\['experiment=mulvprl'\] now compose another training.*"
        r"stages\.contrastive\.monitor was 'val/other', is 'val/loss'\. A changed arm is a new arm",
    ):
        run_study(study, paths, "mulvprl-study", 1, trainer, FakeFlyer(), [2], compose=compose)
    assert trainer.trained == []


def reusing_study(root: Path, arm: dict, **changes) -> Path:
    """Study "next" beside the checkout's "screen": arm A as given, and a new arm D."""
    arms = {"A": arm, "D": {"train": ["experiment=mulvprl_categorical", "x=1"]}}
    data = {"name": "next", "seeds": [0, 1, 2], **changes}
    return study_file(root / "conf" / "next", arms, **data)


def test_an_arm_reused_from_another_study_is_copied_not_run_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.chdir(tmp_path)
    path, paths = checkout(tmp_path)
    run_study(load_study(path), paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer(), [0, 1])
    reusing = load_study(reusing_study(tmp_path, {**ARMS["A"], "reuse": "screen"}))
    store = tmp_path / "results" / "studies" / "next"
    here = StudyPaths(tmp_path / "outputs" / "studies" / "next", store, tmp_path / "next.md")
    capsys.readouterr()
    main(["--dry-run", str(reusing.path)])  # copies nothing
    plan = capsys.readouterr().out.splitlines()
    assert [line[:7].strip() for line in plan[:4]] == ["no need", "reuse", "to do", "to do"]
    assert not store.exists()
    trainer, flyer = FakeTrainer(), FakeFlyer()
    run_study(reusing, here, "mulvprl-study", 1, trainer, flyer)
    # screen flew A at seeds 0 and 1: only seed 2's A, and the new arm, are run
    assert trainer.trained == [("D", 0), ("D", 1), ("A", 2), ("D", 2)]
    assert flyer.flown == [("D", 0), ("D", 1), ("A", 2), ("D", 2)]
    for seed in (0, 1):
        for part in ("flights.jsonl", "manifest.json", "metrics.json"):
            mine = store / "flights" / "A" / f"seed={seed}" / part
            assert (
                mine.read_bytes()
                == (paths.store / "flights" / "A" / f"seed={seed}" / part).read_bytes()
            )
        assert (
            store / "training" / "A" / "runs" / "mulvprl" / f"seed={seed}" / "metrics.json"
        ).is_file()
    assert not (store / "flights" / "A" / "seed=2" / "reused.json").exists()
    table = study_table(store)
    assert "A's seed(s) 0, 1: reused from study `screen`" in table
    assert "| A | 3 | 0, 1, 2 |" in table
    # a later session finds them stored and copies nothing again
    trainer, flyer = FakeTrainer(), FakeFlyer()
    run_study(reusing, here, "mulvprl-study", 1, trainer, flyer)
    assert trainer.trained == flyer.flown == []


@pytest.mark.parametrize(
    ("arm", "changes", "message"),
    [
        ({"train": ["experiment=mulvprl"], "fly": ["v=1"]}, {}, r"screen has no arm A with this"),
        ({"train": ["experiment=mulvprl_enc"]}, {}, r"screen has no arm A with this one's train"),
        ({"train": ["experiment=mulvprl"]}, {"suite": "heldout"}, r"screen flew the heldout_small"),
        (
            {"train": ["experiment=mulvprl"]},
            {"flight_seeds": [1]},
            r"screen flew the heldout_small suite at flight seeds \[0\], this study the "
            r"heldout_small suite at \[1\]",
        ),
        (
            {"train": ["experiment=mulvprl"]},
            {"suite": "sealed", "decision": "d"},
            r"the sealed suite's flights are flown for one",
        ),
        (
            {"train": ["experiment=mulvprl"], "reuse": "next"},
            {},
            r"expected another study than this one",
        ),
        ({"train": ["experiment=mulvprl"], "reuse": "gone"}, {}, r"no stored study gone \("),
    ],
)
def test_a_reused_arm_must_be_the_same_arm_on_the_same_suite(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, arm: dict, changes: dict, message: str
) -> None:
    monkeypatch.chdir(tmp_path)
    path, paths = checkout(tmp_path)
    run_study(load_study(path), paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer(), [0])
    reusing = load_study(reusing_study(tmp_path, {"reuse": "screen", **arm}, **changes))
    here = StudyPaths(
        tmp_path / "out", tmp_path / "results" / "studies" / "next", tmp_path / "n.md"
    )
    with pytest.raises(MulvprlError, match=r"next\.yaml: arms\.A\.reuse: " + message):
        run_study(reusing, here, "mulvprl-study", 1, FakeTrainer(), FakeFlyer())


# --- the table --------------------------------------------------------------------------------


def stored_study(tmp_path: Path, confirmatory: Sequence[str] = (), **changes) -> Path:
    store = tmp_path / "store"
    store.mkdir()
    path = study_file(tmp_path, confirmatory=list(confirmatory), **changes)
    (store / STUDY_FILE).write_text(path.read_text())
    for arm, seed in SUCCESSES:
        lender = "A" if arm == "B" else arm
        ckpt = f"/runs/{lender}/seed={seed}/head/best.ckpt"
        write_flight(store / "flights" / arm / f"seed={seed}", arm, seed, ckpt, [arm])
    for arm, alarms in (("A", (0.0, 0.43, 0.02)), ("C", (0.01, 0.0, 0.0))):  # A and C train
        for seed, alarm in enumerate(alarms):
            run = store / "training" / arm / "runs" / "mulvprl" / f"seed={seed}"
            run.mkdir(parents=True)
            metrics = {"seed": seed, "test/coll_false_alarm_free": alarm}
            (run / "metrics.json").write_text(json.dumps(metrics))
    return store


def test_comparisons_pair_what_shares_a_checkpoint_and_welch_the_rest(tmp_path: Path) -> None:
    store = stored_study(tmp_path, confirmatory=["C"])
    study = load_study(store / STUDY_FILE)
    b_row, c_row = compare_arms(study, stored_arm_flights(store, study))
    rate = {arm: np.array([SUCCESSES[arm, s] / 10 for s in (0, 1, 2)]) for arm in "ABC"}
    paired = stats.ttest_rel(rate["B"], rate["A"])
    welch = stats.ttest_ind(rate["C"], rate["A"], equal_var=False)
    assert b_row.paired and b_row.test.test == "paired t" and not b_row.confirmatory
    assert b_row.test.p_value == pytest.approx(paired.pvalue, rel=1e-9)
    low, high = paired.confidence_interval(0.95)
    assert (b_row.test.low, b_row.test.high) == pytest.approx((low, high), rel=1e-9)
    assert not c_row.paired and c_row.test.test == "Welch t" and c_row.confirmatory
    assert c_row.test.p_value == pytest.approx(welch.pvalue, rel=1e-9)
    low, high = welch.confidence_interval(0.95)
    assert (c_row.test.low, c_row.test.high) == pytest.approx((low, high), rel=1e-9)
    holm = multipletests([paired.pvalue, welch.pvalue], method="holm")[1]
    assert [b_row.holm_p, c_row.holm_p] == pytest.approx(holm, rel=1e-9)

    text = study_table(store)
    assert text == study_table(store)  # deterministic
    lines = text.splitlines()
    assert lines[0].startswith(
        "Study `screen` (3 arms, reference A) on the heldout_small suite (hash 0123456789ab), "
        "flight seeds 0; training seeds 0, 1, 2 declared; flown by at least one arm: 0, 1, 2."
    )
    # A: 6, 7, 5 of 10; exploration: rooms, rooms, office, office, deadend are flights 4–9
    assert "| A | 3 | 0, 1, 2 | 0.60 ± 0.10 | 0.40 ± 0.20 | 0.17 ± 0.29 | 1.00 ± 0.00 |" in text
    # SPL, collisions, the worst seed's success and its collision head's free-view false alarms
    assert "| 0.30 ± 0.05 | 0.10 ± 0.00 | 0.50 (seed 2) | 0.430 (seed 1) |" in text
    assert text.count("| 0.430 (seed 1) |") == 2  # B flies A's checkpoints
    assert "| 0.010 (seed 0) |" in text
    assert (
        f"| B − A | exploratory | paired t | +0.20 [{paired.confidence_interval().low:+.2f}, "
        f"{paired.confidence_interval().high:+.2f}] | {paired.pvalue:.2g} | {holm[0]:.2g} | "
        "n = 3 paired training seeds |"
    ) in text
    assert "| C − A | confirmatory | Welch t | -0.20 [" in text
    assert "| n = 3 + 3 training seeds |" in text and "Not flown yet" not in text


def test_each_seed_is_shown_beside_its_false_alarms_and_the_epochs_it_kept(
    tmp_path: Path,
) -> None:
    store = stored_study(tmp_path)
    run = store / "training" / "A" / "runs" / "mulvprl" / "seed=1"
    (run / ".hydra").mkdir()
    stages = {"contrastive": {"monitor": "val/loss"}, "head": {"monitor": "val/loss"}}
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"stages": stages}))
    curves = ["stage,step,metric,value"]
    curves += [f"contrastive,{10 * i},val/loss,{v}" for i, v in enumerate((3.1, 2.8, 2.9), 1)]
    # the head keeps its first validation (least val/loss), where 6.6 % of free views alarmed
    curves += ["head,5,val/loss,0.4", "head,5,val/coll_false_alarm_free,0.066"]
    curves += ["head,9,val/loss,0.5", "head,9,val/coll_false_alarm_free,0.2"]
    (run / "curves.csv").write_text("\n".join(curves) + "\n")
    lines = study_table(store).splitlines()
    header = lines.index(next(line for line in lines if line.startswith("| training seed |")))
    assert lines[header] == (
        "| training seed | A | B | C | A: free-view false alarms | A: at validation | A: first "
        "stage kept validation | C: free-view false alarms | C: at validation | C: first stage "
        "kept validation |"
    )
    # seed 1: A 7, B 7, C 5 of the 10 flights; A's checkpoint kept stage I's 2nd validation
    assert (
        lines[header + 3] == "| 1 | 0.70 | 0.70 | 0.50 | 0.430 | 0.066 | 2 of 3 | 0.000 | – | ? |"
    )
    assert lines[header + 2].startswith("| 0 | 0.60 | 0.80 | 0.30 | 0.000 | – | ? |")
    assert kept_validation(run) == "2 of 3"
    assert validation_alarms(run) == "0.066"
    stages["head"] = {"monitor": None}  # the last validation
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"stages": stages}))
    assert validation_alarms(run) == "0.200"
    stages["head"] = {"monitor": "val/loss"}
    stages["contrastive"] = {"monitor": "val/loss", "mode": "max"}
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"stages": stages}))
    assert kept_validation(run) == "1 of 3"
    stages["contrastive"] = {"monitor": None}
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"stages": stages}))
    assert kept_validation(run) == "last of 3"
    stages["contrastive"] = {"monitor": "val/flight_progress"}
    (run / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"stages": stages}))
    assert kept_validation(run) == "?"


def test_the_outcomes_are_counted_per_world_kind_with_collisions_split_by_recovery(
    tmp_path: Path,
) -> None:
    study = load_study(study_file(tmp_path, {"A": ARMS["A"]}))

    def flights(*rows: tuple[str, str, int]) -> tuple[dict, ...]:
        return tuple({"world": k, "kind": k, "outcome": o, "recoveries": r} for k, o, r in rows)

    seed0 = flights(("office", "explored", 1), ("route", "collision", 0), ("maze", "trapped", 0))
    seed1 = flights(("route", "reached_end", 0), ("route", "collision", 2))
    seed1 += flights(("route", "timeout", 0), ("office", "trapped", 3))
    runs = [
        ArmFlight(SuiteRun("mulvprl", s, "h", rows), None) for s, rows in ((0, seed0), (1, seed1))
    ]
    lines = outcome_table(study, {"A": runs})
    assert lines[2:5] == [
        "| A | route | 4 | 1 | 1 | 1 | 0 | 1 |",
        "| A | office | 2 | 1 | 0 | 0 | 1 | 0 |",
        "| A | maze | 1 | 0 | 0 | 0 | 1 | 0 |",
    ]


def test_a_study_may_test_the_exploration_worlds_instead(tmp_path: Path) -> None:
    store = stored_study(tmp_path, metric="exploration")
    study = load_study(store / STUDY_FILE)
    b_row, _ = compare_arms(study, stored_arm_flights(store, study))
    # exploration flights are 4-7 and 9 of KINDS; arm-seed k succeeds in flights 0..k-1
    explored = {
        arm: np.array([sum(i < SUCCESSES[arm, s] for i in (4, 5, 6, 7, 9)) / 5 for s in (0, 1, 2)])
        for arm in "AB"
    }
    paired = stats.ttest_rel(explored["B"], explored["A"])
    assert b_row.test.estimate == pytest.approx(1 / 3)
    assert b_row.test.p_value == pytest.approx(paired.pvalue, rel=1e-9)
    text = study_table(store)
    assert "| comparison | claim | test | exploration success difference [95 % CI] |" in text
    assert "each arm − A in exploration success, unit = training seed" in text
    assert "| B − A | exploratory | paired t | +0.33 [" in text


def test_the_tested_metric_is_part_of_the_design(tmp_path: Path) -> None:
    with pytest.raises(MulvprlError, match=r"screen\.yaml: metric: expected one of success, "):
        load_study(study_file(tmp_path, metric="speed"))
    previous = load_study(study_file(tmp_path / "a"))
    changed = load_study(study_file(tmp_path / "b", metric="exploration"))
    with pytest.raises(MulvprlError, match=r"metric differs from"):
        check_design(changed, previous)


# --- the generated block ----------------------------------------------------------------------


def test_the_run_writes_the_document_and_mulvprl_results_checks_its_block(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    path, paths = checkout(tmp_path)
    run_study(load_study(path), paths, "mulvprl-study", 1, FakeTrainer(), FakeFlyer(), seeds=[0])
    doc = paths.doc.read_text()
    assert doc.startswith("# Study `screen`\n\nThe study file `conf/study/screen.yaml`")
    assert "    mulvprl-study conf/study/screen.yaml\n" in doc
    assert "- **B**: (train: A's checkpoints; fly: `controller.recovery.enabled=true`)" in doc
    begin, end = begin_marker("study-screen"), end_marker("study-screen")
    block = doc.split(begin)[1].split(end)[0]
    assert block.strip() == study_table(paths.store).strip()
    assert "Not flown yet: A seed(s) 1, 2; B seed(s) 1, 2; C seed(s) 1, 2." in block
    (block,) = study_blocks(tmp_path)
    assert (block.doc, block.name) == (Path("docs/experiments/screen.md"), "study-screen")
    assert (block.doc, block.name) in {(b.doc, b.name) for b in document_blocks(tmp_path)}
    assert check_documents(tmp_path, study_blocks(tmp_path)) == []
    paths.doc.write_text(doc.replace("| A | 1 | 0 | 0.60 |", "| A | 1 | 0 | 0.70 |"))
    (diff,) = check_documents(tmp_path, study_blocks(tmp_path))
    assert "docs/experiments/screen.md (committed)" in diff and "+| A | 1 | 0 | 0.60 |" in diff
    assert write_documents(tmp_path, study_blocks(tmp_path)) == [paths.doc]
    assert paths.doc.read_text() == doc


# --- end to end -------------------------------------------------------------------------------


@pytest.mark.slow
def test_a_study_end_to_end_at_a_tiny_budget_and_resumes(
    tiny_sim_root: Path, tmp_path: Path
) -> None:
    train = [
        f"data.root={tiny_sim_root}", "data.simulate=null", "data.batch_size=8",
        f"data.width={TINY_SIZE[0]}", f"data.height={TINY_SIZE[1]}", "trainer.max_steps=2",
        "~callbacks.progress_bar", "trainer.accelerator=cpu", "logger=csv",
    ]  # fmt: skip
    arms = {
        "A": {"train": ["experiment=mulvprl", *train]},
        "B": {"checkpoint_of": "A", "fly": ["controller.recovery.enabled=true"]},
    }
    study_file(tmp_path / "conf" / "study", arms, seeds=[0])
    (tmp_path / "results").mkdir()
    command = [
        sys.executable,
        "-m",
        "mulvprl.apps.study",
        "conf/study/screen.yaml",
        "--threads",
        "1",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}

    def study() -> subprocess.CompletedProcess:
        return subprocess.run(
            command, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=900
        )

    first = study()
    assert first.returncode == 0, first.stderr[-3000:]
    out = tmp_path / "outputs" / "studies" / "screen"
    manifests = {
        arm: json.loads((out / "flights" / arm / "seed=0" / "manifest.json").read_text())
        for arm in "AB"
    }
    assert manifests["A"]["ckpt"] == manifests["B"]["ckpt"]  # B flies A's checkpoint
    assert manifests["A"]["suite"] == "heldout_small"
    assert not (out / "runs" / "B").exists()
    store = tmp_path / "results" / "studies" / "screen"
    assert (store / "training" / "A" / "runs" / "mulvprl" / "seed=0" / "metrics.json").is_file()
    assert sorted(p.parent.name for p in (store / "flights").glob("*/seed=0")) == ["A", "B"]
    text = (tmp_path / "docs" / "experiments" / "screen.md").read_text()
    assert "| A | 1 | 0 |" in text and "| B − A | exploratory | paired t |" in text
    assert check_documents(tmp_path, study_blocks(tmp_path)) == []

    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("metrics.json")}
    again = study()
    assert again.returncode == 0, again.stderr[-3000:]
    assert {p: p.stat().st_mtime_ns for p in out.rglob("metrics.json")} == stamps
    assert "mulvprl-study: train" not in again.stdout and "flew" not in again.stdout


def test_the_app_stores_in_the_checkout_where_there_is_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    outside = paths_of(parse_args(["s.yaml"]), "screen")
    assert outside.store == tmp_path / "outputs" / "studies" / "screen" / "results"
    assert outside.doc == tmp_path / "outputs" / "studies" / "screen" / "screen.md"
    (tmp_path / "results").mkdir()
    inside = paths_of(parse_args(["s.yaml", "--out", "o"]), "screen")
    assert inside.out == tmp_path / "o"
    assert inside.store == tmp_path / "results" / "studies" / "screen"
    assert inside.doc == tmp_path / "docs" / "experiments" / "screen.md"
