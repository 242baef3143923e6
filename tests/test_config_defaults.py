"""Each options record's defaults are written once, in the library's dataclass: every composed
config holds them, except where a config file sets a value on purpose (listed here), so that the
Python API and the command line cannot drift apart (they did: free_view_share 0.0 against 0.3)."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest
from omegaconf import OmegaConf
from shared import compose_app

from mulvprl.conf.schemas import SCHEMAS, SIMULATE_APP_KEYS, defaults_of
from mulvprl.control import ControllerParams, FlightLimits
from mulvprl.datamodules import simulator_options
from mulvprl.memory import MemoryOptions
from mulvprl.sim import LEGACY_OPTIONS, CameraOptions, RecorderOptions
from mulvprl.training import DaggerOptions, FlightValidationOptions

# (app, node) -> the library record whose defaults the node holds, less the fields set elsewhere
NODES: dict[tuple[str, str], tuple[type, tuple[str, ...]]] = {
    ("train", "data.simulate"): (RecorderOptions, ("width", "height")),
    ("train", "flight_validation"): (FlightValidationOptions, ()),
    ("train", "dagger"): (DaggerOptions, ()),
    ("train", "memory"): (MemoryOptions, ()),
    ("fly", "controller"): (ControllerParams, ()),
    ("fly", "limits"): (FlightLimits, ()),
    ("fly", "camera"): (CameraOptions, ()),
}
# Values a config file sets on purpose, by the choice that sets them.
INTENDED: dict[str, dict[str, Any]] = {
    # the run's own data: flight validation and DAgger fly the worlds it was recorded with
    "": {
        "flight_validation.scale": "small",
        "flight_validation.seed": 0,
        "dagger.scale": "small",
        "dagger.seed": 0,
    },
}
# Every choice of the groups that can touch these nodes.
CHOICES = [
    *(f"experiment={name}" for name in ("mulvprl", "dronet_sl", "deepexplorer_sil", "vivit_cl")),
    "debug=quick",
    "debug=smoke",
    "protocol=sim",
    "logger=many",
    "trainer=ddp_cpu",
]


def composed(app: str, node: str, *overrides: str) -> dict[str, Any]:
    cfg = compose_app(app, *overrides)
    return OmegaConf.to_container(OmegaConf.select(cfg, node), resolve=True)


def test_every_options_record_has_a_structured_config() -> None:
    records = {cls for cls, _ in SCHEMAS.values()}
    assert records == {cls for cls, _ in NODES.values()}
    assert set(SIMULATE_APP_KEYS).isdisjoint(f.name for f in dataclasses.fields(RecorderOptions))


@pytest.mark.parametrize(("app", "node"), list(NODES), ids=lambda v: str(v))
def test_composed_nodes_hold_the_library_defaults(app: str, node: str) -> None:
    cls, exclude = NODES[(app, node)]
    expected = defaults_of(cls, exclude)
    for key, value in INTENDED[""].items():
        if key.startswith(f"{node}."):
            expected[key.removeprefix(f"{node}.")] = value
    assert composed(app, node) == expected


@pytest.mark.parametrize("choice", CHOICES)
def test_no_config_group_changes_a_default_unless_listed(choice: str) -> None:
    cfg = compose_app("train", choice)
    for (app, node), (cls, exclude) in NODES.items():
        if app != "train":
            continue
        values = OmegaConf.to_container(OmegaConf.select(cfg, node), resolve=True)
        defaults = defaults_of(cls, exclude)
        changed = {k: v for k, v in values.items() if defaults[k] != v}
        intended = {
            k.removeprefix(f"{node}."): v
            for k, v in INTENDED[""].items()
            if k.startswith(f"{node}.")
        }
        assert set(values) == set(defaults), (choice, node)
        assert set(changed) <= set(intended), (choice, node, changed)


def test_the_python_api_records_what_the_command_lines_record() -> None:
    cfg = compose_app("train")
    train = simulator_options(
        OmegaConf.to_container(cfg.data.simulate, resolve=True), cfg.data.width, cfg.data.height
    )
    assert train == RecorderOptions(width=cfg.data.width, height=cfg.data.height)
    simulate = OmegaConf.to_container(compose_app("simulate", "out=/tmp/x"), resolve=True)
    options = {k: v for k, v in simulate.items() if k not in SIMULATE_APP_KEYS}
    assert RecorderOptions.from_mapping(options) == RecorderOptions()
    # today's default records free views; the baseline of datasets from before the options not
    assert RecorderOptions().free_view_share == 0.3
    assert LEGACY_OPTIONS.free_view_share == 0.0
    assert LEGACY_OPTIONS.changes() == {}
    assert RecorderOptions().changes() == {"free_view_share": 0.3}


def test_randomise_spellings_compose(tmp_path) -> None:
    # OmegaConf has no unions: the node takes true, false or a mapping, the library validates it
    for spelling, expected in (("true", True), ("{brightness: 0.2}", {"brightness": 0.2})):
        values = composed("train", "data.simulate", f"data.simulate.randomise={spelling}")
        assert values["randomise"] == expected
    with pytest.raises(Exception, match=r"data\.simulate\.colour"):
        compose_app("train", "data.simulate.colour=1")
