"""SupCR and SupCon (vectorised, O(B² log B)) against references that loop over the positive
index j as the Rank-N-Contrast code does, at B = 48, 256, 1024: forward + backward time and the
largest difference in value. Writes bench/results/losses.json."""

from __future__ import annotations

import json
import time
from pathlib import Path

import torch
import torch.nn.functional as F
from reference_losses import supcon_loss_reference, supcr_loss_reference

from mulvprl.losses import supcon_loss, supcr_loss

RESULTS = Path(__file__).resolve().parent / "results" / "losses.json"


def timed(fn, *inputs, repeats: int = 3) -> tuple[float, float]:
    """Best forward+backward seconds over `repeats`, and the value."""
    best, value = float("inf"), 0.0
    for _ in range(repeats):
        leaves = [x.detach().requires_grad_() for x in inputs[:2]]
        start = time.perf_counter()
        loss = fn(*leaves, *inputs[2:])
        loss.backward()
        best = min(best, time.perf_counter() - start)
        value = loss.item()
    return best, value


def main() -> None:
    torch.manual_seed(0)
    rows = []
    for b in (48, 256, 1024):
        p = F.normalize(torch.randn(b, 128), dim=1)
        f = F.normalize(torch.randn(b, 128), dim=1)
        steer = torch.round(torch.rand(b) * 40) / 20 - 1  # 41 levels: ties, as real labels
        coll = (torch.rand(b) > 0.5).float()
        for name, fast, ref, y in (
            ("supcr", supcr_loss, supcr_loss_reference, steer),
            ("supcon", supcon_loss, supcon_loss_reference, coll),
        ):
            t_fast, v_fast = timed(fast, p, f, y, 0.25)
            t_ref, v_ref = timed(ref, p, f, y, 0.25, repeats=1 if b == 1024 else 3)
            rows.append(
                {
                    "loss": name,
                    "batch": b,
                    "vectorised_s": t_fast,
                    "reference_s": t_ref,
                    "speed_up": t_ref / t_fast,
                    "abs_diff": abs(v_fast - v_ref),
                }
            )
            print(rows[-1], flush=True)
    RESULTS.parent.mkdir(exist_ok=True)
    result = {
        "command": "python bench/bench_losses.py",
        "threads": torch.get_num_threads(),
        "rows": rows,
    }
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    print("| loss | B | vectorised | loop over j | speed-up | abs. difference |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['loss']} | {r['batch']} | {r['vectorised_s'] * 1e3:.1f} ms | "
            f"{r['reference_s'] * 1e3:.0f} ms | {r['speed_up']:.0f}× | {r['abs_diff']:.1e} |"
        )


if __name__ == "__main__":
    main()
