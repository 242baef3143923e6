"""Losses of the baselines of SPEC §3: ACO+CL, DroNet+SupCR, ViViT+CL and DeepExplorer+SIL, as
functions of tensors and as the loss modules their stages train with.

The two-view losses (`ACOLoss`, `SupCRViewLoss`, `PositivenessLoss`) take the projections of view
`a` (anchor) and view `b` (contrast), {head: (N, D)}, and the N steering sequences' labels
{"label": (N,), "label_seq": (N, L)}; `TwoViewStage` symmetrises them.

Our readings of the papers where they leave room:
- ACO (Zhang et al. 2022) trains MoCo with a queue; here both terms contrast in-batch: an
  instance InfoNCE between two views (positive = the other view of the same image) and an
  action-conditioned term on a second head where j is a positive of i if |steer_i − steer_j| < ε
  (i itself always is), in SupCon's form. Total = instance + action_weight·action.
- ViViT+CL (Zheng et al. 2022) weights pairs by the "positiveness" of their labels: each sample's
  consecutive steering labels form a vector, w_ij = max(0, cos(v_i, v_j)), and the loss is SupCon
  with these soft positives. A sample always weights itself 1, so a zero label vector (straight
  flight) still has its own pair as the positive instead of dividing by zero.
- DeepExplorer (He et al. 2023, steering-regression variant of the MulVPRL paper): its source's
  four terms (`deepexplorer_loss`), the action classification replaced by MSE on steering.
"""

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from mulvprl.losses.contrastive import supcr_loss, weighted_contrast_loss
from mulvprl.precision import at_least_float32
from mulvprl.tasks import STEER_KEY

Views = dict[str, Tensor]


def aco_loss(
    instance_q: Tensor,
    instance_k: Tensor,
    action_q: Tensor,
    action_k: Tensor,
    steer: Tensor,
    temperature: float,
    epsilon: float = 0.05,
    action_weight: float = 1.0,
) -> dict[str, Tensor]:
    """ACO's loss from two views' L2-normalised (N, D) projections of its two heads.

    `instance_*` come from the instance head, `action_*` from the action head, view q and view k
    of the same N images; `steer` (N,) is the steering label. Returns {"loss", "instance",
    "action"}; plain means over the N anchors.
    """
    n = steer.shape[0]
    identity = torch.eye(n, dtype=torch.bool, device=steer.device)
    close = (steer[:, None] - steer[None, :]).abs() < epsilon
    out = {
        "instance": weighted_contrast_loss(instance_q, instance_k, identity, temperature),
        "action": weighted_contrast_loss(action_q, action_k, close | identity, temperature),
    }
    out["loss"] = out["instance"] + action_weight * out["action"]
    return out


def positiveness(label_vectors: Tensor) -> Tensor:
    """(N, N) weights max(0, cos(v_i, v_j)) of (N, L) label vectors, with 1 on the diagonal."""
    unit = F.normalize(label_vectors, dim=1)
    weights = (unit @ unit.mT).clamp(min=0)
    return weights.fill_diagonal_(1.0)


def positiveness_weighted_loss(
    anchor: Tensor,
    contrast: Tensor,
    label_vectors: Tensor,
    temperature: float,
    batch_size: int | None = None,
) -> Tensor:
    """ViViT+CL contrast of (N, D) embeddings weighted by `positiveness(label_vectors)`.

    `label_vectors` (N, L) holds each sample's L consecutive steering labels, oldest first.
    """
    if label_vectors.ndim != 2 or label_vectors.shape[0] != anchor.shape[0]:
        raise ValueError(
            f"label_vectors {tuple(label_vectors.shape)} must be ({anchor.shape[0]}, L)"
        )
    weights = positiveness(label_vectors)
    return weighted_contrast_loss(anchor, contrast, weights, temperature, batch_size)


def deepexplorer_loss(
    steer_pred: Tensor,
    steer_label: Tensor,
    step_steer_pred: Tensor,
    step_steer_label: Tensor,
    step_predicted: Tensor,
    step_observed: Tensor,
    predicted_feature: Tensor,
    actual_feature: Tensor,
) -> dict[str, Tensor]:
    """DeepExplorer's loss (its train/utils.py `gather_all_losses`), the action terms as MSE on
    steering; the four terms are summed with weight 1 and no target is detached.

    - "step_mse": the head on every pair of consecutive observed frames (R, T−1) against the
      steering of the pair's earlier frame (its `motionplanner` term over the whole sequence);
    - "step_feature": each observed frame's embedding predicted from the state before it
      (N, T−1, D) against the embedding itself (`current_feat_pred` vs `feat_embed_no_future`);
    - "mse": the head on [z_t ⊕ z'_{t+n}] (R,) against the steering of frame t (`reinforced`);
    - "feature": z'_{t+n} (N, D) against Enc(x_{t+n}) (`nextstep_feat_pred` vs
      `nextstep_obs_embed`).

    The steering terms hold the R steering sequences (R may be 0), the feature terms all N
    sequences (predicting a frame needs no label). Means over elements, as the source's.
    """
    mse = _steer_mse(steer_pred, steer_label)
    step_mse = _steer_mse(step_steer_pred, step_steer_label)
    step_feature = F.mse_loss(at_least_float32(step_predicted), at_least_float32(step_observed))
    feature = F.mse_loss(at_least_float32(predicted_feature), at_least_float32(actual_feature))
    return {
        "loss": step_mse + step_feature + mse + feature,
        "mse": mse,
        "step_mse": step_mse,
        "step_feature": step_feature,
        "feature": feature,
    }


def _steer_mse(pred: Tensor, label: Tensor) -> Tensor:
    # float32 even under autocast, as in mulsl_loss.
    pred = at_least_float32(pred.reshape(label.shape))
    # A batch without steering samples still trains the predictor (zero term with a grad_fn).
    return pred.sum() * 0 if pred.numel() == 0 else F.mse_loss(pred, label.to(pred.dtype))


class ACOLoss(nn.Module):
    """`aco_loss` of two views' "instance" and "action" projections."""

    def __init__(
        self, temperature: float, epsilon: float = 0.05, action_weight: float = 1.0
    ) -> None:
        super().__init__()
        self.temperature = temperature
        self.epsilon = epsilon
        self.action_weight = action_weight

    def forward(self, a: Views, b: Views, labels: dict[str, Tensor]) -> dict[str, Tensor]:
        return aco_loss(
            a["instance"],
            b["instance"],
            a["action"],
            b["action"],
            labels["label"],
            self.temperature,
            self.epsilon,
            self.action_weight,
        )


class SupCRViewLoss(nn.Module):
    """DroNet+SupCR: `supcr_loss` between two views' "steer" projections, a plain mean over the
    N anchors."""

    def __init__(self, temperature: float) -> None:
        super().__init__()
        self.temperature = temperature

    def forward(self, a: Views, b: Views, labels: dict[str, Tensor]) -> dict[str, Tensor]:
        return {"loss": supcr_loss(a[STEER_KEY], b[STEER_KEY], labels["label"], self.temperature)}


class PositivenessLoss(nn.Module):
    """ViViT+CL: `positiveness_weighted_loss` between two views' "steer" projections, weighted by
    the sequences' label vectors (the steering labels of their observed frames)."""

    def __init__(self, temperature: float) -> None:
        super().__init__()
        self.temperature = temperature

    def forward(self, a: Views, b: Views, labels: dict[str, Tensor]) -> dict[str, Tensor]:
        loss = positiveness_weighted_loss(
            a[STEER_KEY], b[STEER_KEY], labels["label_seq"], self.temperature
        )
        return {"loss": loss}


class DeepExplorerLoss(nn.Module):
    """`deepexplorer_loss`: DeepExplorer's four terms, weight 1 each (SPEC §3; no settings)."""

    def forward(
        self,
        steer_pred: Tensor,
        steer_label: Tensor,
        step_steer_pred: Tensor,
        step_steer_label: Tensor,
        step_predicted: Tensor,
        step_observed: Tensor,
        predicted_feature: Tensor,
        actual_feature: Tensor,
    ) -> dict[str, Tensor]:
        """See `deepexplorer_loss` for the shapes; returns {"loss", "mse", "step_mse",
        "step_feature", "feature"}."""
        return deepexplorer_loss(
            steer_pred,
            steer_label,
            step_steer_pred,
            step_steer_label,
            step_predicted,
            step_observed,
            predicted_feature,
            actual_feature,
        )
