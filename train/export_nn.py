#!/usr/bin/python3
"""Export a PyTorch network to the nn runtime's model file (nn/FORMAT.md).

The module is traced with torch.fx. Supported: Conv2d (any stride, padding,
dilation; groups=1), BatchNorm2d right after a conv (folded into it), ReLU
right after a conv, linear or add (fused), MaxPool2d, AvgPool2d,
AdaptiveAvgPool2d(1), torch.flatten(x, 1), Linear, residual add and
F.normalize(dim=1). `x * s` on the input, before a conv, is folded into that
conv. Anything else is refused with the node named, never exported wrongly.

Used as a library (export(module, input_shape, path)) by the training code,
or as a tool:

  /usr/bin/python3 train/export_nn.py --in-channels 6 --width 32 --size 64 -o drnet.sfnn
  /usr/bin/python3 train/export_nn.py --checkpoint drnet.pt --size 64 -o drnet.sfnn

With --write-input/--write-output it also writes a seeded random input and
PyTorch's output for it (raw little-endian float32, C x H x W and the
outputs concatenated), which the C++ tests compare against.
"""
import argparse
import operator
import os
import struct
import sys
import zlib

import numpy as np
import torch
import torch.fx
import torch.nn as nn
import torch.nn.functional as F
from torch.fx.passes.shape_prop import ShapeProp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from nets import ResNet18  # noqa: E402

FORMAT_VERSION = 1
CONV2D, ADD, MAX_POOL, AVG_POOL, GLOBAL_AVG_POOL, FLATTEN, FULLY_CONNECTED, L2_NORMALIZE = range(1, 9)
NO_WINDOW = (1, 1, 1, 1, 0, 0, 0, 0, 1, 1)


class ExportError(Exception):
    pass


def _pair(v):
    return (v, v) if isinstance(v, int) else tuple(v)


class _Graph:
    def __init__(self):
        self.tensors = []   # (c, h, w)
        self.layers = []    # dicts
        self.weights = []   # numpy float32 arrays, concatenated at the end
        self.weight_floats = 0
        self.producer = {}  # tensor index -> layer dict

    def tensor(self, shape):
        if len(shape) == 4:
            _, c, h, w = shape
        elif len(shape) == 2:
            c, h, w = shape[1], 1, 1
        else:
            raise ExportError(f"tensor of shape {tuple(shape)} (batch 1, C x H x W or C expected)")
        self.tensors.append((int(c), int(h), int(w)))
        return len(self.tensors) - 1

    def layer(self, kind, inputs, output, window=NO_WINDOW, relu=False, count_include_pad=True, eps=0.0):
        layer = dict(kind=kind, inputs=list(inputs), output=output, window=window, relu=relu,
                     count_include_pad=count_include_pad, eps=eps, weight=None, bias=None)
        self.layers.append(layer)
        self.producer[output] = layer
        return layer

    def pack(self, layers_weights):
        offsets = []
        for w, b in layers_weights:
            wo = self.weight_floats
            self.weights.append(w.reshape(-1))
            self.weight_floats += w.size
            bo = self.weight_floats
            self.weights.append(b.reshape(-1))
            self.weight_floats += b.size
            offsets.append((wo, w.size, bo, b.size))
        return offsets


def _section(tag, payload):
    head = struct.pack("<4sI", tag, len(payload))
    return head + struct.pack("<I", zlib.crc32(head)) + payload + struct.pack("<I", zlib.crc32(payload))


def _encode(graph, outputs):
    weights_of = [(l["weight"], l["bias"]) for l in graph.layers if l["weight"] is not None]
    offsets = iter(graph.pack(weights_of))
    g = bytearray(struct.pack("<I", len(graph.tensors)))
    for c, h, w in graph.tensors:
        g += struct.pack("<III", c, h, w)
    g += struct.pack("<I", len(graph.layers))
    for l in graph.layers:
        g += struct.pack("<II", l["kind"], len(l["inputs"]))
        g += struct.pack(f"<{len(l['inputs'])}I", *l["inputs"])
        g += struct.pack("<I", l["output"])
        g += struct.pack("<10I", *l["window"])
        g += struct.pack("<If", (1 if l["relu"] else 0) | (2 if l["count_include_pad"] else 0), l["eps"])
        g += struct.pack("<4Q", *(next(offsets) if l["weight"] is not None else (0, 0, 0, 0)))
    g += struct.pack("<I", len(outputs)) + struct.pack(f"<{len(outputs)}I", *outputs)
    flat = np.concatenate(graph.weights).astype("<f4") if graph.weights else np.zeros(0, "<f4")
    w = struct.pack("<Q", flat.size) + flat.tobytes()
    header = b"SPFNNET\0" + struct.pack("<II", FORMAT_VERSION, 2)
    header += struct.pack("<I", zlib.crc32(header))
    return header + _section(b"GRPH", bytes(g)) + _section(b"WGHT", w)


def _conv_window(m):
    kh, kw = _pair(m.kernel_size)
    sh, sw = _pair(m.stride)
    if isinstance(m.padding, str):
        raise ExportError(f"conv padding '{m.padding}' (give numbers)")
    ph, pw = _pair(m.padding)
    dh, dw = _pair(m.dilation)
    return (kh, kw, sh, sw, ph, pw, ph, pw, dh, dw)


def _pool_window(kernel, stride, padding, name):
    kh, kw = _pair(kernel)
    sh, sw = _pair(stride if stride is not None else kernel)
    ph, pw = _pair(padding)
    return (kh, kw, sh, sw, ph, pw, ph, pw, 1, 1)


def trace_graph(module, input_shape):
    """The module as the runtime's graph: (graph, output tensor indices)."""
    module = module.eval()
    traced = torch.fx.symbolic_trace(module)
    with torch.no_grad():
        ShapeProp(traced).propagate(torch.zeros(1, *input_shape))
    modules = dict(traced.named_modules())
    graph = _Graph()
    value = {}          # fx node -> tensor index
    input_scale = {}    # tensor index -> pending scale (x * s, folded into the next conv)
    outputs = []

    def shape(node):
        return node.meta["tensor_meta"].shape

    def fusable(node, src):
        """The layer writing node `src`'s tensor, when `node` is its only reader."""
        layer = graph.producer.get(value[src])
        return layer if layer is not None and len(src.users) == 1 else None

    for node in traced.graph.nodes:
        op, target = node.op, node.target
        mod = modules.get(target) if op == "call_module" else None
        where = f"node '{node.name}' ({op} {target})"
        if op == "placeholder":
            if graph.tensors:
                raise ExportError(f"{where}: one input only")
            value[node] = graph.tensor(shape(node))
        elif op == "output":
            outs = node.args[0] if isinstance(node.args[0], (tuple, list)) else [node.args[0]]
            outputs = [value[o] for o in outs]
        elif op == "call_function" and target in (operator.mul, torch.mul) and \
                isinstance(node.args[1], (int, float)) and node.args[0] in value:
            t = value[node.args[0]]
            if t != 0:
                raise ExportError(f"{where}: scaling is folded only on the network input")
            value[node] = t
            input_scale[t] = input_scale.get(t, 1.0) * float(node.args[1])
        elif isinstance(mod, nn.Conv2d):
            if mod.groups != 1 or mod.padding_mode != "zeros":
                raise ExportError(f"{where}: grouped or non-zero-padded conv")
            src = value[node.args[0]]
            w = mod.weight.detach().double()
            b = mod.bias.detach().double() if mod.bias is not None else torch.zeros(mod.out_channels, dtype=torch.float64)
            w = w * input_scale.get(src, 1.0)
            out = graph.tensor(shape(node))
            layer = graph.layer(CONV2D, [src], out, window=_conv_window(mod))
            layer["weight"], layer["bias"] = w, b
            value[node] = out
        elif isinstance(mod, nn.BatchNorm2d):
            src = node.args[0]
            layer = fusable(node, src)
            if layer is None or layer["kind"] != CONV2D or layer["relu"]:
                raise ExportError(f"{where}: batch norm only straight after a conv it alone reads")
            gamma = mod.weight.detach().double() if mod.affine else torch.ones(mod.num_features, dtype=torch.float64)
            beta = mod.bias.detach().double() if mod.affine else torch.zeros(mod.num_features, dtype=torch.float64)
            k = gamma / torch.sqrt(mod.running_var.detach().double() + mod.eps)
            layer["weight"] = layer["weight"] * k.view(-1, 1, 1, 1)
            layer["bias"] = (layer["bias"] - mod.running_mean.detach().double()) * k + beta
            value[node] = value[src]
        elif isinstance(mod, nn.ReLU) or (op == "call_function" and target in (F.relu, torch.relu)):
            src = node.args[0]
            layer = fusable(node, src)
            if layer is None or layer["kind"] not in (CONV2D, FULLY_CONNECTED, ADD) or layer["relu"]:
                raise ExportError(f"{where}: ReLU only straight after a conv, linear or add it alone reads")
            layer["relu"] = True
            value[node] = value[src]
        elif isinstance(mod, nn.MaxPool2d) or (op == "call_function" and target is F.max_pool2d):
            if mod is not None:
                k, s, p, d, ceil = mod.kernel_size, mod.stride, mod.padding, mod.dilation, mod.ceil_mode
            else:
                raise ExportError(f"{where}: use nn.MaxPool2d")
            if _pair(d) != (1, 1) or ceil or getattr(mod, "return_indices", False):
                raise ExportError(f"{where}: max pool with dilation, ceil_mode or indices")
            out = graph.tensor(shape(node))
            graph.layer(MAX_POOL, [value[node.args[0]]], out, window=_pool_window(k, s, p, where))
            value[node] = out
        elif isinstance(mod, nn.AvgPool2d):
            if mod.ceil_mode or mod.divisor_override is not None:
                raise ExportError(f"{where}: avg pool with ceil_mode or divisor_override")
            out = graph.tensor(shape(node))
            graph.layer(AVG_POOL, [value[node.args[0]]], out,
                        window=_pool_window(mod.kernel_size, mod.stride, mod.padding, where),
                        count_include_pad=mod.count_include_pad)
            value[node] = out
        elif isinstance(mod, nn.AdaptiveAvgPool2d):
            if _pair(mod.output_size) != (1, 1):
                raise ExportError(f"{where}: adaptive avg pool to 1 x 1 only")
            out = graph.tensor(shape(node))
            graph.layer(GLOBAL_AVG_POOL, [value[node.args[0]]], out)
            value[node] = out
        elif op == "call_function" and target is torch.flatten:
            start = node.args[1] if len(node.args) > 1 else node.kwargs.get("start_dim", 0)
            in_shape = shape(node.args[0])
            if start != 1 or len(in_shape) != 4 or in_shape[2] != 1 or in_shape[3] != 1:
                raise ExportError(f"{where}: flatten(x, 1) of a C x 1 x 1 tensor only")
            out = graph.tensor(shape(node))
            graph.layer(FLATTEN, [value[node.args[0]]], out)
            value[node] = out
        elif isinstance(mod, nn.Linear):
            src = value[node.args[0]]
            if graph.tensors[src][1:] != (1, 1):
                raise ExportError(f"{where}: linear on a C x 1 x 1 tensor only")
            out = graph.tensor(shape(node))
            layer = graph.layer(FULLY_CONNECTED, [src], out)
            layer["weight"] = mod.weight.detach().double() * input_scale.get(src, 1.0)
            layer["bias"] = mod.bias.detach().double() if mod.bias is not None else \
                torch.zeros(mod.out_features, dtype=torch.float64)
            value[node] = out
        elif op == "call_function" and target in (operator.add, torch.add) and len(node.args) == 2 and \
                all(a in value for a in node.args) and not node.kwargs:
            a, b = value[node.args[0]], value[node.args[1]]
            if graph.tensors[a] != graph.tensors[b]:
                raise ExportError(f"{where}: add of different shapes")
            out = graph.tensor(shape(node))
            graph.layer(ADD, [a, b], out)
            value[node] = out
        elif op == "call_function" and target is F.normalize:
            dim = node.args[2] if len(node.args) > 2 else node.kwargs.get("dim", 1)
            p = node.args[1] if len(node.args) > 1 else node.kwargs.get("p", 2.0)
            eps = node.args[3] if len(node.args) > 3 else node.kwargs.get("eps", 1e-12)
            if dim != 1 or p != 2.0:
                raise ExportError(f"{where}: normalize(p=2, dim=1) only")
            out = graph.tensor(shape(node))
            graph.layer(L2_NORMALIZE, [value[node.args[0]]], out, eps=float(eps))
            value[node] = out
        elif op == "get_attr":
            raise ExportError(f"{where}: parameters used outside a layer")
        else:
            raise ExportError(f"{where}: not supported by the nn runtime")
    for t, s in input_scale.items():
        if any(t in l["inputs"] and l["kind"] not in (CONV2D, FULLY_CONNECTED) for l in graph.layers):
            raise ExportError("the input scale can be folded only when convs or linears alone read the input")
    for l in graph.layers:
        if l["weight"] is not None:
            w = l["weight"]
            if w.dim() == 4:
                w = w.permute(0, 2, 3, 1)  # O I KH KW -> O KH KW I
            l["weight"] = w.contiguous().float().numpy()
            l["bias"] = l["bias"].float().numpy()
    return graph, outputs


def export(module, input_shape, path):
    """Writes `module` (eval mode) for inputs of `input_shape` (C, H, W) to `path`."""
    graph, outputs = trace_graph(module, tuple(input_shape))
    data = _encode(graph, outputs)
    partial = str(path) + ".partial"
    with open(partial, "wb") as f:
        f.write(data)
    os.replace(partial, path)
    return graph


def randomise_batch_norm(module, seed):
    """Non-trivial running statistics and affine parameters, so that folding is tested."""
    g = torch.Generator().manual_seed(seed)
    for m in module.modules():
        if isinstance(m, nn.BatchNorm2d):
            n = m.num_features
            with torch.no_grad():
                m.running_mean.copy_(torch.rand(n, generator=g) * 0.4 - 0.2)
                m.running_var.copy_(torch.rand(n, generator=g) * 0.5 + 0.75)
                m.weight.copy_(torch.rand(n, generator=g) * 0.5 + 0.75)
                m.bias.copy_(torch.rand(n, generator=g) * 0.2 - 0.1)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Network options build train/nets.py's ResNet18 (random weights unless "
                                       "--checkpoint gives a state dict).")
    p.add_argument("-o", "--output", required=True, help="model file to write (.sfnn)")
    p.add_argument("--checkpoint", help="state dict (torch.save) to load into the network")
    p.add_argument("--in-channels", type=int, default=6)
    p.add_argument("--width", type=int, default=32, help="64 = the paper's ResNet-18, 32 = half width")
    p.add_argument("--fc-dim", type=int, default=512)
    p.add_argument("--outputs", type=int, default=7)
    p.add_argument("--input-scale", type=float, default=1.0, help="multiplies the input (folded into conv1)")
    p.add_argument("--embedding", action="store_true", help="fc to fc-dim then L2 normalisation (FRNet)")
    p.add_argument("--size", type=int, default=64, help="input height and width")
    p.add_argument("--seed", type=int, default=0, help="weights and input of a random network")
    p.add_argument("--write-input", help="also write a seeded random input (float32 C x H x W)")
    p.add_argument("--input-range", type=float, default=1.0, help="the random input is uniform in +-this")
    p.add_argument("--write-output", help="also write PyTorch's output for that input (float32)")
    args = p.parse_args(argv)

    torch.manual_seed(args.seed)
    net = ResNet18(in_channels=args.in_channels, width=args.width, fc_dim=args.fc_dim, outputs=args.outputs,
                   input_scale=args.input_scale, embedding=args.embedding)
    if args.checkpoint:
        state = torch.load(args.checkpoint, map_location="cpu")
        if isinstance(state, dict) and "model" in state and not any(k.startswith("conv1") for k in state):
            state = state["model"]
        net.load_state_dict(state)
    else:
        randomise_batch_norm(net, args.seed)
    net.eval()
    shape = (args.in_channels, args.size, args.size)
    try:
        graph = export(net, shape, args.output)
    except ExportError as e:
        print(f"export_nn: {e}", file=sys.stderr)
        return 1
    macs = sum(int(np.prod(graph.tensors[l["output"]][1:])) * l["weight"].size
               for l in graph.layers if l["weight"] is not None)
    print(f"{args.output}: {len(graph.layers)} layers, {len(graph.tensors)} tensors, "
          f"{graph.weight_floats} weights, {macs / 1e6:.1f} MMAC")
    if args.write_input or args.write_output:
        g = torch.Generator().manual_seed(args.seed + 1)
        x = (torch.rand(1, *shape, generator=g) * 2 - 1) * args.input_range
        if args.write_input:
            x.numpy().astype("<f4").tofile(args.write_input)
        if args.write_output:
            with torch.no_grad():
                y = net(x)
            y.numpy().astype("<f4").tofile(args.write_output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
