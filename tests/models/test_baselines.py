import pytest
import torch
from torch import nn

from mulvprl.errors import CheckpointError, MulvprlError
from mulvprl.models import (
    Conv3DStack,
    DeepExplorerHead,
    DeepExplorerNet,
    FactorisedViViT,
    GRUTemporal,
    KerasLinear,
    LSTMTemporal,
    MulVPRLEncoder,
    PilotNet,
    ResNetEncoder,
    TaskHeads,
    count_parameters,
)


@pytest.mark.parametrize(("size", "flat"), [((200, 200), 64 * 18 * 18), ((244, 324), 64 * 23 * 33)])
def test_pilotnet_shape_and_flatten_size(size, flat):
    net = PilotNet(size)
    assert net.fc[1].in_features == flat
    assert net(torch.rand(2, 1, *size)).shape == (2, 10)
    # 5 convs (24, 36, 48, 64, 64) + FC 100-50-10 + steering Linear(10, 1)
    convs = (25 * 24 + 24) + (25 * 24 * 36 + 36) + (25 * 36 * 48 + 48)
    convs += (9 * 48 * 64 + 64) + (9 * 64 * 64 + 64)
    fcs = (flat * 100 + 100) + (100 * 50 + 50) + (50 * 10 + 10) + 11
    assert count_parameters(net) + count_parameters(TaskHeads(10, ("steer",))) == convs + fcs


def test_pilotnet_too_small_is_an_error():
    with pytest.raises(MulvprlError, match="input_size"):
        PilotNet((40, 40))


@pytest.mark.parametrize(("depth", "params"), [(18, 11_170_240), (34, 21_278_400)])
def test_resnet_parameter_counts(depth, params):
    # torchvision's resnet18/34 without fc, with a 1-channel first conv (-2 · 64·7·7).
    assert count_parameters(ResNetEncoder(depth), keras_style=False) == params


def test_resnet_shape_any_size():
    net = ResNetEncoder(18).eval()
    assert net(torch.rand(1, 1, 64, 80)).shape == (1, 512)
    assert net.out_dim == 512
    with pytest.raises(MulvprlError, match="depth"):
        ResNetEncoder(50)


def test_resnet_loads_a_local_file_strictly(tmp_path):
    source = ResNetEncoder(18)
    path = tmp_path / "r18.pt"
    torch.save(source.state_dict(), path)
    loaded = ResNetEncoder(18, weights_path=str(path))
    torch.testing.assert_close(loaded.layer4[1].conv2.weight, source.layer4[1].conv2.weight)

    bad = dict(source.state_dict())
    bad["extra.weight"] = torch.zeros(1)
    torch.save(bad, path)
    with pytest.raises(CheckpointError, match="unexpected"):
        ResNetEncoder(18, weights_path=str(path))
    with pytest.raises(CheckpointError, match="layer"):
        torch.save(source.state_dict(), path)
        ResNetEncoder(34, weights_path=str(path))
    with pytest.raises(CheckpointError, match="not found"):
        ResNetEncoder(18, weights_path=str(tmp_path / "none.pt"))


def test_resnet_accepts_an_rgb_classifier_file_for_grey_input(tmp_path):
    rgb = ResNetEncoder(18, in_channels=3)
    state = dict(rgb.state_dict())
    state["fc.weight"], state["fc.bias"] = torch.zeros(1000, 512), torch.zeros(1000)
    path = tmp_path / "imagenet.pt"
    torch.save(state, path)
    grey = ResNetEncoder(18, in_channels=1, weights_path=str(path)).eval()
    rgb.eval()
    x = torch.rand(1, 1, 32, 32)
    torch.testing.assert_close(grey(x), rgb(x.expand(-1, 3, -1, -1)), atol=1e-5, rtol=1e-4)


def test_3d_lstm_shape_and_time_mixing():
    stack = Conv3DStack(1, (4, 8))
    frames = torch.rand(2, 5, 1, 32, 40)
    feats = stack(frames)
    assert feats.shape == (2, 5, 8)
    heads = TaskHeads(16, ("steer",))
    assert heads(nn.Sequential(stack, LSTMTemporal(8, 16, 1))(frames))["steer"].shape == (2,)
    one_layer = Conv3DStack(1, (4,)).eval()
    changed = frames.clone()
    changed[:, 3] = 0.0
    # one 3-frame kernel: step t sees frames t-1..t+1, so only steps 2..4 see frame 3
    diff = (one_layer(changed) - one_layer(frames)).abs().sum(dim=(0, 2))
    assert diff[:2].sum() == 0 and (diff[2:] > 0).all()


def test_vivit_shape_and_frame_order_matters():
    vivit = FactorisedViViT((32, 40), num_frames=4, patch_size=8, dim=16, num_heads=2, mlp_dim=32)
    frames = torch.rand(2, 4, 1, 32, 40)
    out = vivit(frames)
    assert out.shape == (2, 16) and vivit.out_dim == 16
    assert not torch.allclose(out, vivit(frames.flip(1)), atol=1e-5)
    assert vivit(frames[:, :2]).shape == (2, 16)
    with pytest.raises(MulvprlError, match="num_frames"):
        vivit(torch.rand(1, 5, 1, 32, 40))


def _deepexplorer() -> DeepExplorerNet:
    return DeepExplorerNet(
        ResNetEncoder(18), LSTMTemporal(512, 512, 2), nn.Linear(512, 512), DeepExplorerHead(512)
    )


def test_deepexplorer_has_about_16m_parameters():
    # ResNet18 11.17 M + LSTM 4.20 M + predictor 0.26 M + head 0.53 M (paper: "16M")
    assert count_parameters(_deepexplorer(), keras_style=False) == 16_161_729


def test_deepexplorer_outputs_and_single_encoder_pass():
    net = DeepExplorerNet(
        MulVPRLEncoder((40, 48)), GRUTemporal(128, 32), KerasLinear(32, 128), DeepExplorerHead(128)
    ).eval()
    frames, future = torch.rand(3, 4, 1, 40, 48), torch.rand(3, 1, 40, 48)
    out = net(frames, future)
    assert out["steer"].shape == (3,)
    assert out["predicted"].shape == out["future"].shape == (3, 128)
    torch.testing.assert_close(out["future"], net.encoder(future))
    torch.testing.assert_close(net(frames)["steer"], out["steer"])
    assert "future" not in net(frames)
    assert net.tasks == ("steer",)
    assert len(net.l2_kernels()) == 6
