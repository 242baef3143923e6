from pathlib import Path

import pytest
from hydra.utils import instantiate
from omegaconf.errors import MissingMandatoryValue
from shared import compose_config

from mulvprl.datamodules import NavigationDataModule, data_preprocess
from mulvprl.sim import RecorderOptions

CONF = Path(__file__).resolve().parents[2] / "conf" / "data"


def _compose(name: str, tmp_path: Path, *data: str):
    """The data group as the train config composes it, with `data.<key>=<value>` overrides."""
    return compose_config(
        f"data={name}",
        "seed=7",
        f"paths.data_dir={tmp_path / 'd'}",
        f"paths.cache_dir={tmp_path / 'c'}",
        *(f"data.{override}" for override in data),
    )


@pytest.mark.parametrize(
    ("name", "size", "batch"),
    [("sim", (96, 128), 48), ("hdin", (244, 324), 48), ("dronet", (200, 200), 32)],
)
def test_each_dataset_config_instantiates_its_preprocessing(
    tmp_path: Path, name: str, size: tuple, batch: int
) -> None:
    cfg = _compose(name, tmp_path, f"root={tmp_path / 'DIR'}")
    dm = instantiate(cfg.data)
    assert isinstance(dm, NavigationDataModule)
    assert dm.image_size == size == data_preprocess(cfg.data).output_size
    assert (dm.batch_size, dm.seed, dm.name) == (batch, 7, name)
    assert (dm.history, dm.step, dm.future, dm.start) == (3, 2, True, "skip")
    assert dm.cache_dir == tmp_path / "c"


def test_sim_root_names_scale_seed_size_and_the_options_key(tmp_path: Path) -> None:
    cfg = _compose("sim", tmp_path, "width=108", "height=80", "simulate.scale=tiny")
    options = RecorderOptions(scale="tiny", width=108, height=80)
    assert cfg.data.root == str(tmp_path / "d" / "sim" / f"tiny-s0-108x80-{options.key}")
    assert instantiate(cfg.data).image_size == (80, 108)
    assert instantiate(cfg.data).recorder_options == options


@pytest.mark.parametrize(
    "override",
    [
        "data.simulate.free_view_share=0.0",
        "data.simulate.collision_label=ttc",
        "data.simulate.randomise=true",
        "data.simulate.randomise={brightness:0.3}",
        "data.simulate.apply_to=[training]",
    ],
)
def test_each_lever_from_the_command_line_names_another_dataset(override: str) -> None:
    default = compose_config("data=sim").data.root
    root = compose_config("data=sim", override).data.root
    assert root != default and Path(root).parent == Path(default).parent
    assert Path(root).name.startswith("small-s0-128x96-")


@pytest.mark.parametrize("name", ["hdin", "dronet"])
def test_real_datasets_need_a_root(tmp_path: Path, name: str) -> None:
    with pytest.raises(MissingMandatoryValue, match=r"data.root"):
        instantiate(_compose(name, tmp_path).data)


@pytest.mark.parametrize(("name", "mirror"), [("hdin", False), ("dronet", False), ("sim", True)])
def test_only_the_simulator_mirrors_by_default(tmp_path: Path, name: str, mirror: bool) -> None:
    """Tables 2–5 of the paper train without mirroring; `sim` is our own data (docs/datasets.md)."""
    cfg = _compose(name, tmp_path, f"root={tmp_path / 'DIR'}")
    assert instantiate(cfg.data).mirror_train is mirror


def test_table6_preset_mirrors_hdin() -> None:
    cfg = compose_config("preset=table6", "data.root=/data/HDIN")
    assert (cfg.data.name, cfg.data.mirror_train) == ("hdin", True)
    assert compose_config("data=hdin", "data.root=/data/HDIN").data.mirror_train is False
