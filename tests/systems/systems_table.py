"""The 15 systems of the paper (SPEC §3) and what each must produce."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class System:
    stages: tuple[str, ...]
    tasks: tuple[str, ...]
    frames: int
    paper_params: float | None  # Table 3 at 324×244, if the paper gives it
    streams: bool = True  # one encoder pass per frame (False: the encoder sees the whole window)


SYSTEMS = {
    "dronet_sl": System(("train",), ("steer", "coll"), 1, 0.3e6),
    "nvidia_cnn_sl": System(("train",), ("steer",), 1, None),
    "lstm3d_sl": System(("train",), ("steer",), 4, None, streams=False),
    "aco_cl": System(("contrastive", "head"), ("steer",), 1, None),
    "vivit_cl": System(("contrastive", "head"), ("steer",), 4, None, streams=False),
    "dronet_supcr": System(("contrastive", "head"), ("steer",), 1, None),
    "deepexplorer_sil": System(("train",), ("steer",), 10, 16e6),
    "mulvprl": System(("contrastive", "head"), ("steer", "coll"), 4, 2.0e6),
    "mulvprl_enc": System(("train",), ("steer", "coll"), 1, 1.6e6),
    "mulvprl_enc_gru": System(("train",), ("steer", "coll"), 4, 1.9e6),
    "mulvprl_no_cls_proj_cls_mlp": System(("contrastive", "head"), ("steer",), 4, 2.0e6),
    "mulvprl_no_cls_mlp": System(("contrastive", "head"), ("steer",), 4, 2.0e6),
    "deepexplorer_mulvprl": System(("train",), ("steer",), 4, 2.0e6),
    "mulvprl_no_reg_proj_reg_mlp": System(("contrastive", "head"), ("coll",), 4, 2.0e6),
    "mulvprl_no_reg_mlp": System(("contrastive", "head"), ("coll",), 4, 2.0e6),
}

# Overrides that let a system's windows fit the tiny dataset's 9–10-frame trajectories.
TINY_OVERRIDES = {"deepexplorer_sil": ("data.start=pad",)}
