"""Network definitions shared by training (train/train_drnet.py) and export
(train/export_nn.py). Plain torch.nn modules that torch.fx can trace, so the
exporter sees every conv, batch norm, ReLU, pool, add and linear layer.

ResNet18 is the paper's backbone: a 7x7/2 stem with batch norm, ReLU and a
3x3/2 max pool, four stages of two BasicBlocks, global average pooling, then
a fully connected layer of `fc_dim` with ReLU and a linear head of `outputs`.
`width` 64 is the paper's network, 32 the half-width one this project ships
for registration (a quarter of the multiply-accumulates). `input_scale`
multiplies the input first (coordinate maps are in mm; the exporter folds
the factor into the first convolution, which is exact because padding is 0).
With `embedding=True` the head is a single linear layer of `fc_dim` followed
by L2 normalisation (FRNet's 512-d embedding).
"""
import torch
import torch.nn as nn
import torch.nn.functional as F


class BasicBlock(nn.Module):
    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = None
        if stride != 1 or cin != cout:
            self.downsample = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, 0, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x):
        identity = x if self.downsample is None else self.downsample(x)
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + identity)


class ResNet18(nn.Module):
    def __init__(self, in_channels=6, width=32, fc_dim=512, outputs=7, input_scale=1.0, embedding=False):
        super().__init__()
        self.input_scale = float(input_scale)
        self.embedding = embedding
        w = width
        self.conv1 = nn.Conv2d(in_channels, w, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(w)
        self.maxpool = nn.MaxPool2d(3, 2, 1)
        chans = [w, 2 * w, 4 * w, 8 * w]
        layers, cin = [], w
        for i, c in enumerate(chans):
            stride = 1 if i == 0 else 2
            layers.append(nn.Sequential(BasicBlock(cin, c, stride), BasicBlock(c, c, 1)))
            cin = c
        self.layer1, self.layer2, self.layer3, self.layer4 = layers
        self.avgpool = nn.AdaptiveAvgPool2d(1)
        if embedding:
            self.fc = nn.Linear(cin, fc_dim)
            self.head = None
        else:
            self.fc = nn.Linear(cin, fc_dim)
            self.head = nn.Linear(fc_dim, outputs)

    def forward(self, x):
        x = x * self.input_scale
        x = self.maxpool(F.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        x = torch.flatten(self.avgpool(x), 1)
        if self.embedding:
            return F.normalize(self.fc(x), dim=1)
        return self.head(F.relu(self.fc(x)))


def multiply_accumulates(model, shape):
    """Multiply-accumulates of one inference at batch 1 (convs and linears)."""
    total = 0

    def hook(m, inp, out):
        nonlocal total
        if isinstance(m, nn.Conv2d):
            total += out.numel() * (m.in_channels // m.groups) * m.kernel_size[0] * m.kernel_size[1]
        elif isinstance(m, nn.Linear):
            total += m.in_features * m.out_features

    hs = [m.register_forward_hook(hook) for m in model.modules() if isinstance(m, (nn.Conv2d, nn.Linear))]
    with torch.no_grad():
        model.eval()(torch.zeros(1, *shape))
    for h in hs:
        h.remove()
    return total
