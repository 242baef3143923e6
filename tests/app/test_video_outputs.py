"""mulvprl-video's default output folder: one per footage, even where two share a name."""

from __future__ import annotations

from pathlib import Path

import pytest

from mulvprl.apps.video import default_out


def test_footage_of_the_same_name_in_two_folders_gets_two_output_folders(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("MULVPRL_ROOT", str(tmp_path / "root"))
    ckpt = tmp_path / "run" / "head" / "best.ckpt"
    for folder in ("a/images", "b/images", "x/a/images"):
        (tmp_path / folder).mkdir(parents=True)
    outs = [default_out(ckpt, None, tmp_path / f) for f in ("a/images", "b/images", "x/a/images")]
    assert len(set(outs)) == 3 and len({o.parent for o in outs}) == 1
    assert outs[0].name.startswith("a_images-") and outs[1].name.startswith("b_images-")
    # the same footage, named relatively or not, reruns into the same folder
    monkeypatch.chdir(tmp_path / "a")
    assert default_out(ckpt, None, Path("images")) == outs[0]
    assert default_out(ckpt, None, Path("./images/")) == outs[0]
