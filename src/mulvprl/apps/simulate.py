"""mulvprl-simulate: record a simulator dataset (`mulvprl-simulate out=DIR scale=small seed=0`)."""

from pathlib import Path

from omegaconf import DictConfig

from mulvprl.apps.cli import check_writable, hydra_app
from mulvprl.errors import exit_on_user_error
from mulvprl.sim import record_dataset


@hydra_app("simulate")
def main(cfg: DictConfig) -> None:
    with exit_on_user_error():
        # The dataset is built in a sibling folder of `out` and renamed into place.
        check_writable(Path(cfg.out).parent, "out")
        summary = record_dataset(
            Path(cfg.out),
            scale=cfg.scale,
            seed=cfg.seed,
            width=cfg.width,
            height=cfg.height,
            image_format=cfg.image_format,
            overwrite=cfg.overwrite,
            progress=cfg.progress,
            pictures=cfg.pictures,
        )
    print(summary.table())


if __name__ == "__main__":
    main()
