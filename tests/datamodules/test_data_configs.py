from pathlib import Path

import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf
from omegaconf.errors import MissingMandatoryValue
from shared import compose_config

from mulvprl.datamodules import NavigationDataModule, data_preprocess

CONF = Path(__file__).resolve().parents[2] / "conf" / "data"


def _compose(name: str, tmp_path: Path, **data):
    """The data group as the top config sees it: beside `seed` and `paths`."""
    cfg = OmegaConf.create(
        {"seed": 7, "paths": {"data_dir": str(tmp_path / "d"), "cache_dir": str(tmp_path / "c")}}
    )
    cfg.data = OmegaConf.merge(OmegaConf.load(CONF / f"{name}.yaml"), data)
    return cfg


@pytest.mark.parametrize(
    ("name", "size", "batch"),
    [("sim", (96, 128), 48), ("hdin", (244, 324), 48), ("dronet", (200, 200), 32)],
)
def test_each_dataset_config_instantiates_its_preprocessing(
    tmp_path: Path, name: str, size: tuple, batch: int
) -> None:
    cfg = _compose(name, tmp_path, root=str(tmp_path / "DIR"))
    dm = instantiate(cfg.data)
    assert isinstance(dm, NavigationDataModule)
    assert dm.image_size == size == data_preprocess(cfg.data).output_size
    assert (dm.batch_size, dm.seed, dm.name) == (batch, 7, name)
    assert (dm.history, dm.step, dm.future, dm.start) == (3, 2, True, "skip")
    assert dm.cache_dir == tmp_path / "c"


def test_sim_root_names_scale_seed_and_size(tmp_path: Path) -> None:
    cfg = _compose("sim", tmp_path, width=108, height=80, simulate={"scale": "tiny"})
    assert cfg.data.root == str(tmp_path / "d" / "sim" / "tiny-s0-108x80")
    assert instantiate(cfg.data).image_size == (80, 108)


@pytest.mark.parametrize("name", ["hdin", "dronet"])
def test_real_datasets_need_a_root(tmp_path: Path, name: str) -> None:
    with pytest.raises(MissingMandatoryValue, match=r"data.root"):
        instantiate(_compose(name, tmp_path).data)


@pytest.mark.parametrize(("name", "mirror"), [("hdin", False), ("dronet", False), ("sim", True)])
def test_only_the_simulator_mirrors_by_default(tmp_path: Path, name: str, mirror: bool) -> None:
    """Tables 2–5 of the paper train without mirroring; `sim` is our own data (docs/datasets.md)."""
    cfg = _compose(name, tmp_path, root=str(tmp_path / "DIR"))
    assert instantiate(cfg.data).mirror_train is mirror


def test_table6_preset_mirrors_hdin() -> None:
    cfg = compose_config("preset=table6", "data.root=/data/HDIN")
    assert (cfg.data.name, cfg.data.mirror_train) == ("hdin", True)
    assert compose_config("data=hdin", "data.root=/data/HDIN").data.mirror_train is False
