"""Frozen-backbone features per dataset sample, so that stage II runs the backbone once per sample
instead of once per sample and epoch."""

from __future__ import annotations

from collections.abc import Callable

import torch

Features = torch.Tensor | dict[str, torch.Tensor]


class FeatureCache:
    """The features of each dataset sample, stored the first time a batch holds the sample.

    Valid while the backbone is frozen in eval mode and a sample's frames are the same every
    epoch (no random augmentation): then its features never change, and later epochs only run
    the heads. Memory: samples × feature size values of the features' dtype, on their device.
    """

    def __init__(self) -> None:
        self.values: dict[str, torch.Tensor] = {}
        self.filled = torch.zeros(0, dtype=torch.bool)

    def clear(self) -> None:
        self.values, self.filled = {}, torch.zeros(0, dtype=torch.bool)

    def lookup(self, samples: torch.Tensor, compute: Callable[[], Features]) -> Features:
        """Features of the batch whose dataset indices are `samples` (B,). `compute()` gives the
        features of the whole batch; it is called when the batch holds a sample not stored yet.

        Computing the whole batch, not just its new samples, keeps the backbone's input shape
        that of every batch: a sample's stored features are then bit for bit the same whichever
        batch they came from, so a run resumed mid-stage (empty cache) ends exactly like an
        uninterrupted one.
        """
        index = samples.detach().cpu().long()
        self._grow(int(index.max()) + 1 if len(index) else 0)
        new = ~self.filled[index]
        if new.any():
            features = compute()
            as_dict = features if isinstance(features, dict) else {"": features}
            for key, value in as_dict.items():
                if key not in self.values:
                    self.values[key] = value.new_empty((len(self.filled), *value.shape[1:]))
                self.values[key][index[new].to(value.device)] = value.detach()[new.to(value.device)]
            self.filled[index[new]] = True
            return features
        out = {key: value[index.to(value.device)] for key, value in self.values.items()}
        return out.get("", out)

    def _grow(self, size: int) -> None:
        if size <= len(self.filled):
            return
        size = max(size, 2 * len(self.filled))
        filled = torch.zeros(size, dtype=torch.bool)
        filled[: len(self.filled)] = self.filled
        self.filled = filled
        for key, value in self.values.items():
            grown = value.new_empty((size, *value.shape[1:]))
            grown[: len(value)] = value
            self.values[key] = grown
