import shutil
import warnings
from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch
from layout_fixtures import COLL_A, STEER_A, STEER_B, frame_id, write_dataset

import mulvprl.sim
from mulvprl.datamodules import NavigationDataModule
from mulvprl.errors import DatasetError, MulvprlError
from mulvprl.sim import RECORDING_FILE, RecorderOptions
from mulvprl.sim.options import write_recording
from mulvprl.tasks import COLL, STEER


def _dm(root: Path, tmp_path: Path, **overrides) -> NavigationDataModule:
    kwargs = dict(
        root=str(root),
        name="tiny",
        width=32,
        height=24,
        history=3,
        step=2,
        batch_size=4,
        eval_batch_size=5,
        cache_dir=str(tmp_path / "cache"),
        seed=0,
        mirror_train=True,
    )
    return NavigationDataModule(**(kwargs | overrides))


@pytest.mark.parametrize("workers", [0, 1])
def test_end_to_end_batches_follow_the_contract(
    dataset_root: Path, tmp_path: Path, workers: int
) -> None:
    dm = _dm(dataset_root, tmp_path, num_workers=workers)
    dm.prepare_data()
    dm.setup("fit")
    loader = dm.train_dataloader()
    assert loader.persistent_workers == (workers > 0)
    assert not loader.pin_memory
    batches = list(loader)
    assert len(batches) == len(loader) == 12 // 4  # 6 windows, mirrored -> 12
    batch = dm.on_after_batch_transfer(batches[0], 0)
    assert batch["frames"].shape == (4, 4, 1, 24, 32)
    assert batch["frames"].dtype == torch.float32
    assert batch["frames"].min() >= 0.0 and batch["frames"].max() <= 1.0
    assert batch["future"].shape == (4, 1, 24, 32)
    assert batch["future"].dtype == torch.float32
    assert batch["label"].shape == (4,) and batch["label"].dtype == torch.float32
    for key in ("task", "experiment", "index"):
        assert batch[key].shape == (4,) and batch[key].dtype == torch.int64
    assert batch["mirrored"].dtype == torch.bool
    assert sum(int(b["mirrored"].sum()) for b in batches) == 6


def test_test_loader_scores_every_frame_padded_without_future(
    dataset_root: Path, tmp_path: Path
) -> None:
    """Whatever the training windows (here k=3, n=2, future, skip, mirrored), testing scores
    every labelled frame once, in order, unmirrored, history padded with the first frame."""
    dm = _dm(dataset_root, tmp_path)
    dm.setup("test")
    batches = list(dm.test_dataloader())
    assert [len(b["label"]) for b in batches] == [5, 5, 5, 2]  # 17 frames, nothing dropped
    experiment = torch.cat([b["experiment"] for b in batches]).tolist()
    index = torch.cat([b["index"] for b in batches]).tolist()
    assert list(zip(experiment, index, strict=True)) == [(0, i) for i in range(9)] + [
        (1, i) for i in range(8)
    ]
    assert not any(b["mirrored"].any() for b in batches)
    assert all("future" not in b for b in batches)
    frames = batches[0]["frames"]  # experiment 0, frames 0..4; t-6, t-4, t-2, t clipped at 0
    ids = [[frame_id(f[0].numpy()) for f in sample] for sample in frames]
    assert ids == [[0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 2], [0, 0, 1, 3], [0, 0, 2, 4]]
    record = dm.scored_frames("testing")
    assert (record["frames_steer"], record["frames_coll"]) == (8, 9)


def test_validation_keeps_the_training_windows_and_scores_every_frame(
    dataset_root: Path, tmp_path: Path
) -> None:
    dm = _dm(dataset_root, tmp_path)
    dm.setup("fit")
    # Checkpoint selection (stage I needs the future frame): t in [kn, len - 1 - n], unmirrored.
    (batch,) = list(dm.val_dataloader())
    assert (batch["experiment"].tolist(), batch["index"].tolist()) == ([1], [6])
    assert "future" in batch and not batch["mirrored"].any()
    scored = list(dm.float_batches("validation"))  # what mulvprl-eval split=validation scores
    assert sum(len(b["label"]) for b in scored) == 8 + 9 and "future" not in scored[0]
    with pytest.raises(MulvprlError, match=r"split='training': expected testing or validation"):
        dm.scored_frames("training")


def test_the_fingerprint_is_that_of_the_frame_set(dataset_root: Path, tmp_path: Path) -> None:
    """Independent of the windows, the batch size and the dataset's location; changed by a
    label."""
    record = _dm(dataset_root, tmp_path).scored_frames("testing")
    moved = shutil.copytree(dataset_root, tmp_path / "elsewhere")
    other = _dm(moved, tmp_path, history=0, step=1, future=False, eval_batch_size=3)
    assert other.scored_frames("testing") == record
    labels = moved / "testing" / "collision001" / "labels.txt"
    labels.write_text(labels.read_text().replace("0", "1", 1))
    changed = _dm(moved, tmp_path).scored_frames("testing")
    assert changed["frames_hash"] != record["frames_hash"]
    assert changed["frames_coll"] == record["frames_coll"]


def test_train_label_stats(dataset_root: Path, tmp_path: Path) -> None:
    dm = _dm(dataset_root, tmp_path, history=0, step=1, future=False)
    stats = dm.train_label_stats()
    assert stats["steer_mean"] == pytest.approx(np.mean(STEER_A + STEER_B), abs=1e-6)
    assert stats["steer_count"] == len(STEER_A + STEER_B)
    assert stats["coll_majority"] == 1  # COLL_A holds six 1s and four 0s
    assert stats["coll_majority_rate"] == pytest.approx(np.mean(COLL_A))
    assert stats["coll_count"] == len(COLL_A)


def test_fixed_ratio_reaches_the_train_loader(dataset_root: Path, tmp_path: Path) -> None:
    dm = _dm(dataset_root, tmp_path, history=1, step=1, future=False, steer_fraction=0.5)
    for batch in dm.train_dataloader():
        assert (batch["task"] == STEER).sum() == 2 and (batch["task"] == COLL).sum() == 2


def test_image_size_and_dronet_crop(dataset_root: Path, tmp_path: Path) -> None:
    dm = _dm(dataset_root, tmp_path, width=320, height=240, crop=[40, 240, 60, 260])
    assert dm.image_size == (200, 200)


def test_batch_larger_than_the_training_split(dataset_root: Path, tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=r"training: 12 training samples give no full batch"):
        _dm(dataset_root, tmp_path, batch_size=16).train_dataloader()


def test_missing_root_names_it(tmp_path: Path) -> None:
    dm = _dm(tmp_path / "nowhere", tmp_path)
    with pytest.raises(DatasetError, match=r"nowhere: dataset root not found"):
        dm.prepare_data()


def test_simulated_dataset_is_recorded_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []

    def fake_record(root: Path, **kwargs) -> Path:
        calls.append((root, kwargs))
        write_dataset(root)
        write_recording(root, kwargs["options"], {})
        return root

    monkeypatch.setattr(mulvprl.sim, "record_dataset", fake_record, raising=False)
    simulate = {"scale": "tiny", "seed": 3, "image_format": "png"}
    root = tmp_path / "sim" / "tiny-s3"
    _dm(root, tmp_path, simulate=simulate).prepare_data()
    _dm(root, tmp_path, simulate=simulate).prepare_data()
    options = RecorderOptions(scale="tiny", seed=3, width=32, height=24, image_format="png")
    assert calls == [(root, {"options": options, "progress": True})]
    assert (tmp_path / "cache" / "frames").is_dir()


def test_a_dataset_recorded_with_other_options_is_refused(tmp_path: Path) -> None:
    root = tmp_path / "sim" / "tiny"
    recorded = RecorderOptions(scale="tiny", width=32, height=24, free_view_share=0.5)
    write_dataset(root)
    write_recording(root, recorded, {})
    asked = {"scale": "tiny", "seed": 0, "free_view_share": 0.0}
    with pytest.raises(MulvprlError, match=rf"{root}: .*free_view_share: recorded 0.5, "):
        _dm(root, tmp_path, simulate=asked).prepare_data()
    _dm(root, tmp_path, simulate={**asked, "free_view_share": 0.5}).prepare_data()  # agrees
    (root / RECORDING_FILE).unlink()  # as recorded before the options: fine for the defaults
    with pytest.warns(UserWarning, match=r"holds no recording\.json"):
        _dm(root, tmp_path, simulate=asked).prepare_data()
    with pytest.raises(MulvprlError, match=rf"{root}: holds no recording\.json"):
        _dm(root, tmp_path, simulate={**asked, "randomise": True}).prepare_data()


def test_bad_simulator_options_are_refused_when_configured(tmp_path: Path) -> None:
    with pytest.raises(MulvprlError, match=r"data.simulate.free_view_share=2"):
        _dm(tmp_path, tmp_path, simulate={"scale": "tiny", "free_view_share": 2})
    with pytest.raises(MulvprlError, match=r"data.simulate.colour: not a recorder option"):
        _dm(tmp_path, tmp_path, simulate={"scale": "tiny", "colour": 1})


class _Recorder(L.LightningModule):
    """Records which samples each training step saw; one parameter so the optimiser steps."""

    def __init__(self) -> None:
        super().__init__()
        self.w = torch.nn.Parameter(torch.zeros(1))
        self.seen: list[tuple] = []

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        self.seen.append(
            (
                self.current_epoch,
                tuple(batch["experiment"].tolist()),
                tuple(batch["index"].tolist()),
                tuple(batch["mirrored"].tolist()),
            )
        )
        return (self.w * batch["frames"].mean()).sum() + self.w.square().sum()

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.1)


class _Crash(L.Callback):
    def __init__(self, at_step: int) -> None:
        self.at_step = at_step

    def on_train_batch_end(self, trainer, *args) -> None:
        if trainer.global_step == self.at_step:
            raise RuntimeError("simulated crash")


def _fit(dm, tmp_path: Path, callbacks=(), ckpt_path=None, every_n_steps=3) -> _Recorder:
    """Three epochs; last.ckpt every 3 steps, or (every_n_steps=None) at each epoch end."""
    model = _Recorder()
    save = (
        {"every_n_train_steps": every_n_steps, "save_top_k": 0, "filename": "last"}
        if every_n_steps
        else {"every_n_epochs": 1, "save_on_train_epoch_end": True, "save_top_k": -1}
    )
    trainer = L.Trainer(
        max_epochs=3,
        accelerator="cpu",
        logger=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        default_root_dir=tmp_path,
        num_sanity_val_steps=0,
        limit_val_batches=0,
        callbacks=[
            L.pytorch.callbacks.ModelCheckpoint(dirpath=tmp_path / "ckpt", save_last=True, **save),
            *callbacks,
        ],
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trainer.fit(model, datamodule=dm, ckpt_path=ckpt_path)
    return model


@pytest.mark.parametrize(("workers", "every_n_steps"), [(0, 3), (1, 3), (0, None), (1, None)])
def test_resume_sees_exactly_the_remaining_batches(
    dataset_root: Path, tmp_path: Path, workers: int, every_n_steps: int | None
) -> None:
    kwargs = dict(history=1, step=1, future=False, batch_size=4, num_workers=workers)
    full = _fit(_dm(dataset_root, tmp_path, **kwargs), tmp_path / "a").seen
    per_epoch = len(full) // 3
    assert per_epoch == 54 // 4 and full[:per_epoch] != full[per_epoch : 2 * per_epoch]
    # Lightning runs checkpoint callbacks last: the crash at step 18 comes before a save at 18.
    crash_step = per_epoch + 5
    with pytest.raises(RuntimeError, match="simulated crash"):
        _fit(
            _dm(dataset_root, tmp_path, **kwargs),
            tmp_path / "b",
            [_Crash(crash_step)],
            every_n_steps=every_n_steps,
        )
    resumed = _fit(
        _dm(dataset_root, tmp_path, **kwargs),
        tmp_path / "b",
        ckpt_path=tmp_path / "b" / "ckpt" / "last.ckpt",
        every_n_steps=every_n_steps,
    ).seen
    saved_at = (crash_step - 1) // 3 * 3 if every_n_steps else per_epoch
    assert resumed == full[saved_at:]
