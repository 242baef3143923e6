"""Temporal models: (B, T, D) per-frame embeddings → (B, H) state of the last frame (and, for the
recurrent ones, `steps`: the state after every frame)."""

from __future__ import annotations

import torch
from torch import nn


class GRUTemporal(nn.Module):
    """One GRU layer, last hidden state `c_t`; PyTorch's GRU equals Keras' `reset_after=True`.

    Initialised like Keras: glorot_uniform input kernel, orthogonal recurrent kernel, zero biases.
    """

    def __init__(self, input_dim: int = 128, hidden_dim: int = 256) -> None:
        super().__init__()
        self.gru = nn.GRU(input_dim, hidden_dim, num_layers=1, batch_first=True)
        self.out_dim = hidden_dim
        nn.init.xavier_uniform_(self.gru.weight_ih_l0)
        nn.init.orthogonal_(self.gru.weight_hh_l0)
        nn.init.zeros_(self.gru.bias_ih_l0)
        nn.init.zeros_(self.gru.bias_hh_l0)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        _, h = self.gru(x)
        return h[-1]

    def steps(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, H): the state after every frame (DeepExplorer's per-step predictions)."""
        return self.gru(x)[0]

    def step(self, x: torch.Tensor, h: torch.Tensor | None = None) -> torch.Tensor:
        """Advance the state by one frame (B, D) for streaming inference; h=None starts at zero."""
        _, h_next = self.gru(x.unsqueeze(1), None if h is None else h.unsqueeze(0))
        return h_next[0]


class LSTMTemporal(nn.Module):
    """Stacked LSTM, hidden state of the top layer after the last frame (3D LSTM, DeepExplorer)."""

    def __init__(self, input_dim: int = 512, hidden_dim: int = 512, num_layers: int = 2) -> None:
        super().__init__()
        self.lstm = nn.LSTM(input_dim, hidden_dim, num_layers=num_layers, batch_first=True)
        self.out_dim = hidden_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        _, (h, _) = self.lstm(x)
        return h[-1]

    def steps(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, H): the top layer's state after every frame."""
        return self.lstm(x)[0]


class LastFrame(nn.Module):
    """No temporal model: the embedding of the last frame, for single-frame systems.

    `input_dim=None` leaves `out_dim` to the encoder (`FrameSequenceEncoder` then takes the
    encoder's), for encoders whose size depends on the input (DroNet's flattened 6272 / 10240).
    """

    def __init__(self, input_dim: int | None = 128) -> None:
        super().__init__()
        self.out_dim = input_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x[:, -1]
