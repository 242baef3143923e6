"""A study file (conf/study/<name>.yaml): which arms are compared, how, and at which seeds.

It names a flight suite, its flight seeds, the training seeds and the arms: each arm's
mulvprl-train overrides (`train`), or another arm's checkpoint (`checkpoint_of`), and its
mulvprl-fly overrides (`fly`); an arm may `reuse` another stored study's results of the same arm
(compare/study.py). One arm is the reference; at most MAX_CONFIRMATORY comparisons
with it are declared confirmatory in the file, before the runs, and the others are exploratory.
A mistake in the file is one line naming the file and the key.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from mulvprl.compare.store import RESULTS_DIR
from mulvprl.errors import MulvprlError
from mulvprl.sim import suite as suites

STUDIES = RESULTS_DIR / "studies"  # below a checkout's root: one store per study
DOCS = Path("docs") / "experiments"  # <name>.md: the study's entry in the experiments log
STUDY_FILE, RECORD_FILE = "study.yaml", "study.json"  # the store's copy of the file; sessions
REUSED_FILE = "reused.json"  # in a stored flight another study made: {"study": its name}
MAX_CONFIRMATORY = 4
KEYS = ("name", "suite", "flight_seeds", "seeds", "reference", "confirmatory", "arms")
# decision: suite: sealed only, what its flights are for, in the ledger; metric: what the
# comparisons test (METRICS; default success)
OPTIONAL = ("decision", "metric")
# metric: → (SuiteRun.share's kinds, scoring), the share of flights that succeeded among those
METRICS = {
    "success": (None, None),
    "exploration": (None, "exploration"),
    "offices": (("office",), None),
    "routes": (("route",), None),
}
ARM_KEYS = ("about", "train", "fly", "checkpoint_of", "reuse")
# Overrides the study sets itself, per seed and step: an arm may not
STUDY_TRAIN = ("seed", "hydra")
STUDY_FLY = ("ckpt", "suite", "flight_seeds", "threads", "hydra")
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")  # a folder name and a Hydra value


@dataclass(frozen=True)
class Arm:
    """One arm: how its checkpoints are trained (or whose it flies) and how it flies."""

    name: str
    train: tuple[str, ...]  # mulvprl-train overrides; () where it flies checkpoint_of's
    fly: tuple[str, ...]  # mulvprl-fly overrides
    checkpoint_of: str | None = None
    about: str = ""
    reuse: str | None = None  # a stored study whose results of this arm count as this one's

    def design(self) -> tuple[Any, ...]:
        """What the arm's results depend on (not its description, nor where they were made)."""
        return self.train, self.fly, self.checkpoint_of


@dataclass(frozen=True)
class Study:
    """A study file as read; `path`: where it was read from."""

    name: str
    path: Path
    suite: str
    flight_seeds: tuple[int, ...]
    seeds: tuple[int, ...]
    arms: tuple[Arm, ...]
    reference: str
    confirmatory: tuple[str, ...]
    decision: str | None = None  # suite: sealed: what its flights decide (the ledger's)
    metric: str = "success"  # what the comparisons test, a key of METRICS

    def arm(self, name: str) -> Arm:
        return next(a for a in self.arms if a.name == name)

    def training(self, arm: Arm) -> str:
        """The arm whose run folder holds `arm`'s checkpoints: its lender's (checkpoint_of), else
        the first arm with the same train overrides."""
        own = self.arm(arm.checkpoint_of) if arm.checkpoint_of else arm
        return next(a.name for a in self.arms if a.checkpoint_of is None and a.train == own.train)

    def paired(self, arm: Arm) -> bool:
        """Whether `arm` flies the reference's checkpoints (its seeds pair with the reference's)."""
        return self.training(arm) == self.training(self.arm(self.reference))

    @property
    def comparisons(self) -> tuple[str, ...]:
        """The arms compared with the reference, in the file's order."""
        return tuple(a.name for a in self.arms if a.name != self.reference)


def load_study(path: Path) -> Study:
    """A study file, validated: a mistake is one line naming the file and the key."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as error:
        raise MulvprlError(f"{path}: cannot read the study file ({error.strerror})") from None
    except yaml.YAMLError as error:
        first = str(error).splitlines()[0]
        raise MulvprlError(f"{path}: not a YAML study file ({first})") from None
    return study_from_mapping(data, Path(path))


def study_from_mapping(data: Any, path: Path) -> Study:
    def fail(key: str, expected: str) -> MulvprlError:
        return MulvprlError(f"{path}: {key}: {expected}")

    top = _mapping(data, "(the file)", fail)
    _known(top, (*KEYS, *OPTIONAL), "", fail)
    for key in KEYS:
        if key not in top:
            raise fail(key, "missing (a study names " + ", ".join(KEYS) + ")")
    name = _name(top["name"], "name", fail)
    suite = top["suite"]
    if not isinstance(suite, str) or suite not in suites.SUITES:
        raise fail("suite", f"expected one of {', '.join(suites.SUITES)}, got {suite!r}")
    decision = top.get("decision")
    if suites.suite_name(suite) == suites.SEALED:
        if not (isinstance(decision, str) and decision.strip()):
            raise fail(
                "decision",
                "required with suite: sealed (what its flights decide, e.g. 'final: the new "
                "system vs MulVPRL'; each flight's ledger line records it), got "
                f"{decision!r}",
            )
        decision = decision.strip()
    elif decision is not None:
        raise fail("decision", "only with suite: sealed, whose flights the ledger records")
    metric = top.get("metric", "success")
    if metric not in METRICS:
        raise fail("metric", f"expected one of {', '.join(METRICS)}, got {metric!r}")
    arms_data = _mapping(top["arms"], "arms", fail)
    if not arms_data:
        raise fail("arms", "expected at least one arm")
    arms = tuple(_arm(str(n), v, fail) for n, v in arms_data.items())
    names = [a.name for a in arms]
    for arm in arms:
        lender = arm.checkpoint_of
        where = f"arms.{arm.name}.checkpoint_of"
        if lender is not None and (lender not in names or lender == arm.name):
            raise fail(where, f"expected another arm ({', '.join(names)}), got {lender!r}")
        if lender is not None and dict(zip(names, arms, strict=True))[lender].checkpoint_of:
            raise fail(where, f"{lender} flies another arm's checkpoint; name that arm")
    reference = top["reference"]
    if reference not in names:
        raise fail("reference", f"expected one of the arms ({', '.join(names)}), got {reference!r}")
    confirmatory = _names(top["confirmatory"], "confirmatory", fail)
    for arm in confirmatory:
        if arm not in names or arm == reference:
            raise fail("confirmatory", f"{arm!r}: expected an arm compared with {reference}")
    if len(confirmatory) > MAX_CONFIRMATORY:
        raise fail("confirmatory", f"at most {MAX_CONFIRMATORY} declared comparisons")
    return Study(
        name=name,
        path=path,
        suite=suite,
        flight_seeds=_seeds(top["flight_seeds"], "flight_seeds", fail),
        seeds=_seeds(top["seeds"], "seeds", fail),
        arms=arms,
        reference=str(reference),
        confirmatory=confirmatory,
        decision=decision,
        metric=metric,
    )


def _arm(name: str, data: Any, fail: Callable[[str, str], MulvprlError]) -> Arm:
    where = f"arms.{name}"
    _name(name, where, fail)
    fields = _mapping(data, where, fail)
    _known(fields, ARM_KEYS, f"{where}.", fail)
    if ("train" in fields) == ("checkpoint_of" in fields):
        raise fail(where, "expected train (its own training) or checkpoint_of (an arm's), not both")
    about = fields.get("about", "")
    if not isinstance(about, str):
        raise fail(f"{where}.about", "expected a line of text")
    lender = fields.get("checkpoint_of")
    if lender is not None and not isinstance(lender, str):
        raise fail(f"{where}.checkpoint_of", f"expected an arm's name, got {lender!r}")
    reuse = fields.get("reuse")
    if reuse is not None:
        _name(reuse, f"{where}.reuse", fail)
    train = _overrides(fields.get("train", []), f"{where}.train", STUDY_TRAIN, fail)
    fly = _overrides(fields.get("fly", []), f"{where}.fly", STUDY_FLY, fail)
    return Arm(name, train, fly, lender, about.strip(), reuse)


def _mapping(value: Any, key: str, fail) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise fail(key, f"expected a mapping, got {type(value).__name__}")
    return value


def _known(fields: Mapping[str, Any], known: Sequence[str], prefix: str, fail) -> None:
    for key in fields:
        if key not in known:
            raise fail(f"{prefix}{key}", f"unknown key (expected one of {', '.join(known)})")


def _name(value: Any, key: str, fail) -> str:
    if not isinstance(value, str) or not NAME.match(value):
        raise fail(key, f"expected a name of letters, digits, '_', '-', '.', got {value!r}")
    return value


def _names(value: Any, key: str, fail) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise fail(key, f"expected a list of arms ([] for none), got {value!r}")
    if len(set(value)) != len(value):
        raise fail(key, f"an arm named twice in {value}")
    return tuple(value)


def _seeds(value: Any, key: str, fail) -> tuple[int, ...]:
    ok = isinstance(value, list) and value and all(_is_seed(v) for v in value)
    if not ok or len(set(value)) != len(value):
        raise fail(key, f"expected a list of distinct seeds (integers >= 0), got {value!r}")
    return tuple(value)


def _is_seed(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _overrides(value: Any, key: str, owned: Sequence[str], fail) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise fail(key, f"expected a list of overrides (key=value), got {value!r}")
    for override in value:
        if not isinstance(override, str) or ("=" not in override and override[:1] != "~"):
            raise fail(key, f"expected overrides such as key=value, got {override!r}")
        name = override.split("=", 1)[0].lstrip("~+")
        if any(name == k or name.startswith((f"{k}.", f"{k}/")) for k in owned):
            raise fail(key, f"{override!r}: {name} is set by the study, not by an arm")
    return tuple(value)


def check_design(study: Study, previous: Study) -> None:
    """A study's results stay one study: once `previous` (the copy results were made with) has
    them, the suite, the flight seeds, the reference, the confirmatory comparisons and each of
    its arms' overrides are fixed, and so are the decision and the tested metric. New arms and
    seeds may come."""
    changed = [
        key
        for key in ("suite", "flight_seeds", "reference", "confirmatory", "decision", "metric")
        if getattr(study, key) != getattr(previous, key)
    ]
    old = {a.name: a.design() for a in previous.arms}
    changed += [f"arms.{a.name}" for a in study.arms if old.get(a.name, a.design()) != a.design()]
    if changed:
        raise MulvprlError(
            f"{study.path}: {changed[0]} differs from {previous.path}, which its results were "
            "made with (a changed arm is a new arm: give it a new name; a changed design is a "
            "new study)"
        )


def block_name(name: str) -> str:
    return f"study-{name}"
