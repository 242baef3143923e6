"""mulvprl-simulate: record a simulator dataset (`mulvprl-simulate out=DIR scale=small seed=0`)."""

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mulvprl.apps.cli import check_writable, hydra_app
from mulvprl.apps.user_errors import exit_on_user_error
from mulvprl.conf.schemas import SIMULATE_APP_KEYS
from mulvprl.sim import RecorderOptions, record_dataset


@hydra_app("simulate")
def main(cfg: DictConfig) -> None:
    with exit_on_user_error():
        values = OmegaConf.to_container(cfg, resolve=True)
        options = RecorderOptions.from_mapping(
            {k: v for k, v in values.items() if k not in SIMULATE_APP_KEYS}
        )
        # The dataset is built in a sibling folder of `out` and renamed into place.
        check_writable(Path(cfg.out).parent, "out")
        summary = record_dataset(
            Path(cfg.out),
            options=options,
            overwrite=cfg.overwrite,
            progress=cfg.progress,
            pictures=cfg.pictures,
        )
    print(summary.table())


if __name__ == "__main__":
    main()
