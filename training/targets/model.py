"""The target detector: a tiny CenterNet-style fully-convolutional network, its loss and
its peak decoding.

No normalisation layers at all (plain convolutions with biases and ReLU, residual
branches that start small), so an export's ONNX initializers are exactly the torch
parameters, by name and shape, and `--init-onnx` can load them back 1:1.

Layout (input H x W, any multiple of 16; widths c1..c4, default 16, 32, 64, 128, and
blocks per stride (default 2, 3, 3); shown with 2 each):

    conv3x3 s2 3->c1                                    stride 2 (normalises: below)
    conv3x3 s2 c1->c2, 2 x SepRes(c2)          = f4     stride 4
    conv3x3 s2 c2->c3, 2 x SepRes(c3)          = f8     stride 8
    conv3x3 s2 c3->c4, 2 x SepRes(c4)          = f16    stride 16
    up2(1x1 c4->c3 (f16)) + f8, SepRes(c3)     = p8
    up2(1x1 c3->c2 (p8)) + f4, SepRes(c2), SepRes(c2) = p4
    1x1 heads on p4: heatmap (sigmoid), size (exp of log-size, pixels), offset (sigmoid)

SepRes(c): relu(x + pw1x1(relu(dw3x3(x)))), the depthwise-separable residual block.

The input is RGB 0..1 as it comes; the graph's normalisation is the stem convolution
itself, initialised as if it saw (x - 0.45) / 0.25 (a separate Sub/Div on the full-size
input cost ~10% of the run time under onnxruntime). Its zero padding is raw black.
"""
from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F

STRIDE = 4
MEAN = 0.45
STD = 0.25
LOG_SIZE_MIN = 0.0   # 1 px
LOG_SIZE_MAX = 7.0   # 1097 px
HEAT_BIAS = -2.19    # CenterNet: sigmoid(-2.19) = 0.1


def conv(i, o, k=3, s=1, groups=1):
    return nn.Conv2d(i, o, k, s, k // 2, groups=groups, bias=True)


class SepRes(nn.Module):
    def __init__(self, c: int):
        super().__init__()
        self.dw = conv(c, c, 3, groups=c)
        self.pw = conv(c, c, 1)

    def forward(self, x):
        return F.relu(x + self.pw(F.relu(self.dw(x))))


class Down(nn.Module):
    """conv3x3 stride 2 + ReLU, then `n` SepRes blocks."""

    def __init__(self, i: int, o: int, n: int):
        super().__init__()
        self.conv = conv(i, o, 3, 2)
        self.blocks = nn.Sequential(*[SepRes(o) for _ in range(n)])

    def forward(self, x):
        return self.blocks(F.relu(self.conv(x)))


class TargetNet(nn.Module):
    def __init__(self, num_classes: int = 6, widths=(16, 32, 64, 128), blocks=(2, 3, 3)):
        super().__init__()
        c1, c2, c3, c4 = widths
        self.arch = {"num_classes": num_classes, "widths": list(widths), "blocks": list(blocks)}
        self.stem = conv(3, c1, 3, 2)
        self.down4 = Down(c1, c2, blocks[0])
        self.down8 = Down(c2, c3, blocks[1])
        self.down16 = Down(c3, c4, blocks[2])
        self.lat16 = conv(c4, c3, 1)
        self.merge8 = SepRes(c3)
        self.lat8 = conv(c3, c2, 1)
        self.merge4 = nn.Sequential(SepRes(c2), SepRes(c2))
        self.heat = conv(c2, num_classes, 1)
        self.size = conv(c2, 2, 1)
        self.offset = conv(c2, 2, 1)
        self.reset_parameters()

    def reset_parameters(self):
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, nonlinearity="relu")
                nn.init.zeros_(m.bias)
        # Residual branches start as (near) identities: without normalisation layers this
        # keeps activations at the same scale through the depth at initialisation.
        for m in self.modules():
            if isinstance(m, SepRes):
                m.pw.weight.data.mul_(0.1)
        # Fold the input normalisation (x - MEAN) / STD into the stem's initial weights.
        w = self.stem.weight.data
        w.div_(STD)
        self.stem.bias.data.copy_(-MEAN * w.sum(dim=(1, 2, 3)))
        for head in (self.heat, self.size, self.offset):
            nn.init.normal_(head.weight, std=0.01)
        nn.init.constant_(self.heat.bias, HEAT_BIAS)
        nn.init.constant_(self.size.bias, math.log(16.0))

    def raw(self, image):
        """Heatmap logits, log-size (log pixels) and offset (0..1), all at stride 4."""
        x = F.relu(self.stem(image))
        f4 = self.down4(x)
        f8 = self.down8(f4)
        f16 = self.down16(f8)
        p8 = self.merge8(f8 + F.interpolate(self.lat16(f16), scale_factor=2.0, mode="nearest"))
        p4 = self.merge4(f4 + F.interpolate(self.lat8(p8), scale_factor=2.0, mode="nearest"))
        return self.heat(p4), self.size(p4), torch.sigmoid(self.offset(p4))

    def forward(self, image):
        """The exported graph: heatmap probabilities, size in pixels, offset in cells."""
        heat, log_size, offset = self.raw(image)
        return torch.sigmoid(heat), torch.exp(torch.clamp(log_size, LOG_SIZE_MIN, LOG_SIZE_MAX)), offset


def build_model(arch: dict) -> TargetNet:
    return TargetNet(arch["num_classes"], tuple(arch["widths"]), tuple(arch["blocks"]))


def focal_loss(logits, gt, mask, alpha: float = 2.0, beta: float = 4.0):
    """CenterNet's penalty-reduced focal loss; `gt` has exact 1.0 at peaks, `mask` 0 where
    nothing is learnt (tiny or cut-off targets). Normalised by the number of peaks."""
    pos = (gt >= 1.0).float()
    p = torch.sigmoid(logits)
    pos_loss = F.logsigmoid(logits) * (1 - p).pow(alpha) * pos
    neg_loss = F.logsigmoid(-logits) * p.pow(alpha) * (1 - gt).pow(beta) * (1 - pos) * mask
    n = pos.sum().clamp(min=1.0)
    return -(pos_loss.sum() + neg_loss.sum()) / n


def losses(model, images, batch, size_weight: float, offset_weight: float):
    heat, log_size, offset = model.raw(images)
    hm = focal_loss(heat, batch["heat"], batch["mask"])
    b, y, x = batch["ind"].unbind(1)
    if len(b):
        ls = F.l1_loss(log_size[b, :, y, x], batch["log_size"])
        lo = F.l1_loss(offset[b, :, y, x], batch["offset"])
    else:
        ls = lo = heat.sum() * 0.0
    total = hm + size_weight * ls + offset_weight * lo
    return total, {"heat": hm.item(), "size": ls.item(), "offset": lo.item()}


def decode(heat, size, offset, min_score: float, stride: int = STRIDE):
    """Peaks of one image's outputs (`heat` [C,h,w], `size`/`offset` [2,h,w], numpy or
    torch): 3x3 max-pool NMS per class, score >= min_score. Returns (classes [n],
    scores [n], boxes [n,4] x1 y1 x2 y2 in input pixels)."""
    heat = torch.as_tensor(heat)
    size = torch.as_tensor(size)
    offset = torch.as_tensor(offset)
    hmax = F.max_pool2d(heat[None], 3, 1, 1)[0]
    keep = (heat == hmax) & (heat >= min_score)
    c, y, x = keep.nonzero(as_tuple=True)
    s = heat[c, y, x]
    cx = (x.float() + offset[0, y, x]) * stride
    cy = (y.float() + offset[1, y, x]) * stride
    w, h = size[0, y, x], size[1, y, x]
    boxes = torch.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], 1)
    return c.numpy(), s.numpy(), boxes.numpy()
