"""BatchNorm folding: every BatchNorm of every encoder and the decoder goes, the function
stays (checked on BatchNorm statistics far from the identity), and the placer folds a copy."""

import numpy as np
import pytest
import torch
from torch import nn

from sp_drake.perception.bn_folding import fold_batchnorm
from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig
from sp_drake.perception.placer import SemanticPlacer

SIZE = (48, 64)


def _model(encoder: str) -> CLIPUNet:
    """Random weights and BatchNorm statistics that are not the identity."""
    torch.manual_seed(0)
    model = CLIPUNet(ModelConfig(encoder=encoder, text_encoder="learned", input_size=SIZE,
                                 clip_random_init=encoder == "clip-rn50"), pretrained=False)
    for module in model.modules():
        if isinstance(module, nn.BatchNorm2d):
            module.running_mean.uniform_(-0.5, 0.5)
            module.running_var.uniform_(0.5, 2.0)
            module.weight.data.uniform_(0.5, 1.5)
            module.bias.data.uniform_(-0.2, 0.2)
    return model.eval()


def _batchnorms(model: nn.Module) -> int:
    return sum(isinstance(m, nn.BatchNorm2d) for m in model.modules())


@pytest.mark.parametrize("encoder", ["efficientnet-lite0", "resnet18", "clip-rn50"])
def test_folding_removes_every_batchnorm_and_keeps_the_function(encoder):
    model = _model(encoder)
    x, ids = torch.rand(2, 3, *SIZE), torch.tensor([0, 4])
    with torch.no_grad():
        before = model(x, ids)
        folded = fold_batchnorm(model)
        after = folded(x, ids)
    assert folded is model and _batchnorms(model) == 0
    assert torch.allclose(before, after, atol=1e-4 * float(before.abs().max()) + 1e-5)


def test_a_training_model_is_refused():
    with pytest.raises(ValueError, match="eval mode"):
        fold_batchnorm(_model("resnet18").train())


def test_the_placer_folds_a_copy_and_predicts_as_the_model_does():
    model = _model("efficientnet-lite0")
    placer = SemanticPlacer(model, precision="fp32", peak_margin=0, peak_count=0)  # the map
    assert _batchnorms(model) > 0 and _batchnorms(placer.model) == 0
    image = np.random.default_rng(0).integers(0, 256, (*SIZE, 3), dtype=np.uint8)
    x = torch.from_numpy(image).permute(2, 0, 1).float()[None] / 255
    with torch.no_grad():
        expected = torch.sigmoid(model(x, torch.tensor([0])))[0, 0].numpy()
    got = placer.predict(image, "cushion")  # category id 0
    assert np.abs(got - expected).max() < 1e-4
