"""MulVPRL-Explore (experiment=mulvprl_explore): mulvprl_categorical's model with stage I's last
epoch, the expert's free-space tie-break on the simulator, the recovery behaviour carried in its
checkpoints."""

from __future__ import annotations

from omegaconf import OmegaConf
from shared import compose_config

from mulvprl.apps.paper import OURS, PAPER_SYSTEMS, SYSTEMS
from mulvprl.control.flight_settings import carried_settings

NAME = "mulvprl_explore"


def test_it_is_the_categorical_system_with_the_tie_break_and_the_recovery() -> None:
    cfg = compose_config(f"experiment={NAME}")
    categorical = compose_config(
        "experiment=mulvprl_categorical", "data.simulate.expert_tie_break=free_space"
    )
    assert cfg.system == NAME and cfg.backbone == categorical.backbone
    # stage I keeps its last epoch (explore_last_seal); otherwise the categorical system's stages
    assert cfg.stages.contrastive.monitor is None
    assert categorical.stages.contrastive.monitor == "val/loss"
    categorical.stages.contrastive.monitor = None
    assert cfg.stages == categorical.stages
    # the same recording as the categorical system asked for the tie-break, and not the quickstart's
    assert cfg.data.root == categorical.data.root != compose_config().data.root
    assert cfg.data.simulate.expert_tie_break == "free_space"
    assert carried_settings(cfg.flight, NAME) == {"controller.recovery.enabled": True}
    assert compose_config("experiment=mulvprl_categorical").flight == {}  # the others carry none


def test_on_real_data_it_trains_as_the_categorical_system_with_stage_is_last_epoch() -> None:
    for data in ("hdin", "dronet"):
        cfg = compose_config(f"experiment={NAME}", f"data={data}", "data.root=/x")
        theirs = compose_config(
            "experiment=mulvprl_categorical",
            f"data={data}",
            "data.root=/x",
            "stages.contrastive.monitor=null",
        )
        assert cfg.data == theirs.data and cfg.data.simulate is None
        assert OmegaConf.to_container(cfg.stages) == OmegaConf.to_container(theirs.stages)


def test_the_protocol_trains_it_beside_the_papers_15() -> None:
    assert OURS == (NAME,) and NAME in SYSTEMS and NAME not in PAPER_SYSTEMS
    assert len(PAPER_SYSTEMS) == 15
