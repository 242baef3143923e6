"""The recorder's options: validation, the cache key, and the refusal of a mismatched dataset."""

import json
from dataclasses import fields, replace

import pytest

from mulvprl.errors import MulvprlError
from mulvprl.sim import LEGACY_OPTIONS, SCALES, RecorderOptions, check_recording
from mulvprl.sim.options import RANDOMISE_ALL, SCALE_NAMES, Randomise, write_recording

# One value other than the default for every option, and for every randomisation factor.
OTHER = {
    "scale": "tiny",
    "seed": 1,
    "width": 128,
    "height": 96,
    "image_format": "png",
    "collision_label": "ttc",
    "collision_threshold_m": 1.2,
    "ttc_s": 3.0,
    "flight_speed_mps": 0.2,
    "free_view_share": 0.0,
    "apply_to": ["training"],
    "world_mix": [0.2, 0.3, 0.5],
    "recovery_share": 0.3,
    "open_start_m": [7.0, 9.0],
    "expert_tie_break": "free_space",
    "free_space_headings": 5,
    "free_space_span_deg": 60.0,
    "free_space_m": 1.5,
}
OTHER_FACTOR = {
    "textures": True,
    "lighting": True,
    "brightness": 0.3,
    "contrast": 0.3,
    "noise": 4.0,
    "altitude": 0.1,
    "pitch_deg": 3.0,
    "blur_px": 2.0,
    "widths": 0.2,
    "clutter": 0.5,
}


def test_every_option_and_factor_changes_the_key() -> None:
    assert set(OTHER) | {"randomise"} == {f.name for f in fields(RecorderOptions)}
    assert set(OTHER_FACTOR) == {f.name for f in fields(Randomise)}
    keys = [RecorderOptions().key]
    keys += [RecorderOptions.from_mapping({k: v}).key for k, v in OTHER.items()]
    keys += [
        RecorderOptions.from_mapping({"randomise": {k: v}}).key for k, v in OTHER_FACTOR.items()
    ]
    keys.append(RecorderOptions.from_mapping({"randomise": True}).key)
    assert len(set(keys)) == len(keys)
    assert all(len(k) == 8 and int(k, 16) >= 0 for k in keys)


def test_equal_data_give_equal_keys() -> None:
    """Spellings of the same options: ints for floats, an empty or all-off randomise node, the
    splits in another order."""
    default = RecorderOptions().key
    assert RecorderOptions.from_mapping({"collision_threshold_m": 1, "ttc_s": 2.5}).key == default
    assert RecorderOptions.from_mapping({"randomise": {}}).key == default
    assert RecorderOptions.from_mapping({"randomise": {"brightness": 0.0}}).key == default
    assert RecorderOptions.from_mapping({"apply_to": ["validation", "training"]}).key == default
    assert RecorderOptions.from_mapping({"world_mix": [0.5, 0.35, 0.15]}).key == default
    assert "world_mix" not in RecorderOptions().as_dict()  # added later: keys stay as they were
    assert RecorderOptions.from_mapping({"recovery_share": 0}).key == default
    assert "recovery_share" not in RecorderOptions().as_dict()
    assert RecorderOptions.from_mapping({"open_start_m": [3, 6]}).key == default
    assert "open_start_m" not in RecorderOptions().as_dict()
    assert RecorderOptions(world_mix=(0.0, 0.0, 1.0)).as_dict()["world_mix"] == [0.0, 0.0, 1.0]
    assert RecorderOptions.from_mapping({"randomise": True}).randomise == RANDOMISE_ALL
    # the key is a pure function of the options: written down here, it must never drift
    assert replace(LEGACY_OPTIONS, width=128, height=96).folder_name == "small-s0-128x96-a7bafc6a"
    # today's defaults (free views) are the quickstart's data, as mulvprl-train records them
    assert RecorderOptions(width=128, height=96).folder_name == "small-s0-128x96-b629baf0"


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"colour": 1}, r"sim\.colour: not a recorder option"),
        ({"scale": "huge"}, r"sim\.scale='huge': expected one of tiny, small, paper"),
        ({"seed": -1}, r"sim\.seed=-1: expected an integer >= 0"),
        ({"collision_label": "time"}, r"sim\.collision_label='time': expected one of distance"),
        ({"ttc_s": 0}, r"sim\.ttc_s=0: expected a number in"),
        ({"flight_speed_mps": "fast"}, r"sim\.flight_speed_mps='fast': expected a number"),
        ({"free_view_share": 1.5}, r"sim\.free_view_share=1.5: expected a number in \[0.0, 1.0\]"),
        ({"apply_to": "training"}, r"sim\.apply_to='training': expected a list of splits"),
        ({"world_mix": [0.5, 0.5]}, r"sim\.world_mix=\[0.5, 0.5\]: expected 3 shares >= 0"),
        ({"world_mix": [0.6, 0.6, -0.2]}, r"sim\.world_mix=.*summing to 1"),
        ({"apply_to": ["train"]}, r"sim\.apply_to=\['train'\]: expected a list of splits"),
        ({"open_start_m": [6, 3]}, r"sim\.open_start_m=\[6, 3\]: expected \[low, high\] metres"),
        ({"open_start_m": 5}, r"sim\.open_start_m=5: expected \[low, high\]"),
        ({"randomise": "yes"}, r"sim\.randomise='yes': expected true, false or a mapping"),
        ({"randomise": {"fog": 1}}, r"sim\.randomise\.fog: not a randomisation factor"),
        ({"randomise": {"widths": 0.9}}, r"sim\.randomise\.widths=0.9: expected a number in"),
        ({"randomise": {"textures": 1}}, r"sim\.randomise\.textures=1: expected true or false"),
    ],
)
def test_bad_options_are_user_errors_naming_the_key(values: dict, message: str) -> None:
    with pytest.raises(MulvprlError, match=message):
        RecorderOptions.from_mapping(values, where="sim.")


def test_the_scales_are_the_recorder_s() -> None:
    assert tuple(SCALES) == SCALE_NAMES


def test_a_recording_with_other_options_is_refused_naming_folder_and_keys(tmp_path) -> None:
    recorded = RecorderOptions.from_mapping({"free_view_share": 0.3, "randomise": {"noise": 2}})
    write_recording(tmp_path, recorded, {})
    check_recording(tmp_path, recorded)  # the same options pass
    asked = RecorderOptions.from_mapping(
        {"free_view_share": 0.0, "randomise": {"noise": 2, "textures": True}}
    )
    with pytest.raises(MulvprlError) as error:
        check_recording(tmp_path, asked, where="data.simulate")
    text = str(error.value)
    assert text.startswith(f"{tmp_path}: recorded with other simulator options")
    assert "free_view_share: recorded 0.3, data.simulate asks 0.0" in text
    assert "randomise.textures: recorded False, data.simulate asks True" in text
    assert "randomise.noise" not in text and "delete the folder" in text
    (tmp_path / "recording.json").write_text("{not json")
    with pytest.raises(MulvprlError, match=r"recording\.json: unreadable"):
        check_recording(tmp_path, recorded)
    (tmp_path / "recording.json").unlink()
    # recorded before the options existed: fine for LEGACY_OPTIONS, refused for any lever, free
    # views (today's default) included
    with pytest.raises(MulvprlError, match=r"holds no recording\.json.*without free_view_share"):
        check_recording(tmp_path, recorded)
    with pytest.warns(UserWarning, match=r"taken as recorded with the default options"):
        check_recording(tmp_path, replace(LEGACY_OPTIONS, scale="tiny"))
    with pytest.raises(MulvprlError, match=r"holds no recording\.json.*without free_view_share"):
        check_recording(tmp_path, RecorderOptions(scale="tiny"))


def test_the_recording_states_every_option(tmp_path) -> None:
    options = RecorderOptions.from_mapping({"randomise": True, "apply_to": ["testing"]})
    write_recording(tmp_path, options, {"training": {"collision_frames": 3}})
    recording = json.loads((tmp_path / "recording.json").read_text())
    assert recording["key"] == options.key
    assert (
        RecorderOptions.from_mapping(
            {**recording["options"], "randomise": recording["options"]["randomise"]}
        )
        == options
    )
