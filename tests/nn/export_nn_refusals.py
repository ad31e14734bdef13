#!/usr/bin/python3
"""train/export_nn.py refuses what the runtime cannot run, naming the node,
instead of writing a wrong network. Run by CTest with Debian's Python (torch)."""
import os
import sys
import tempfile

import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "train"))
import export_nn  # noqa: E402


class Sigmoid(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(3, 4, 3)

    def forward(self, x):
        return torch.sigmoid(self.conv(x))


class LoneBatchNorm(nn.Module):
    def __init__(self):
        super().__init__()
        self.bn = nn.BatchNorm2d(3)

    def forward(self, x):
        return self.bn(x)


class CeilPool(nn.Module):
    def __init__(self):
        super().__init__()
        self.pool = nn.MaxPool2d(3, 2, ceil_mode=True)

    def forward(self, x):
        return self.pool(x)


class SharedConvOutput(nn.Module):
    """A ReLU on a conv output that another layer also reads cannot be fused."""

    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(3, 3, 3, padding=1)

    def forward(self, x):
        y = self.conv(x)
        return F.relu(y) + y


class Grouped(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(4, 4, 3, groups=2)

    def forward(self, x):
        return self.conv(x)


def expect_refused(module, shape, words):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.sfnn")
        try:
            export_nn.export(module, shape, path)
        except export_nn.ExportError as e:
            assert words in str(e), f"{type(module).__name__}: '{words}' not in '{e}'"
            assert not os.path.exists(path), "a refused network left a file"
            return
        raise AssertionError(f"{type(module).__name__} was exported")


def main():
    expect_refused(Sigmoid(), (3, 8, 8), "sigmoid")
    expect_refused(LoneBatchNorm(), (3, 8, 8), "batch norm only straight after a conv")
    expect_refused(CeilPool(), (3, 9, 9), "ceil_mode")
    expect_refused(SharedConvOutput(), (3, 8, 8), "ReLU only straight after")
    expect_refused(Grouped(), (4, 8, 8), "grouped")
    print("export_nn refusals: 5 of 5")


if __name__ == "__main__":
    main()
