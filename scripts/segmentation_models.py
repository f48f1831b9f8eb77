"""Segmentation networks of planetary_perception (PyTorch, exported to ONNX for OpenCV dnn).

- Table1Net: the fully convolutional network of the tube-localization paper's Table 1 (three
  convolutions, each followed by 2x2 max-pooling, three deconvolutions), with the kernel sizes and
  strides of the paper at full resolution (2448x2048) or halved for 1224x1024 input. Greyscale
  input, per-pixel softmax over its classes.
- SkyNet: a small encoder-decoder with skip connections for sky / terrain (DeepLab is too big to
  train here).

Both take a [N, 1, H, W] float image in [0, 1] with H and W multiples of `stride` and return
per-pixel class probabilities [N, C, H, W].
"""
import torch
from torch import nn

# Layer tables: (kernel_h, kernel_w), (stride_h, stride_w) per layer, at each supported scale.
TABLE1 = {
    1.0: dict(conv1=((24, 24), (4, 6)), conv2=(8, 8), conv3=(4, 4),
              deconv1=((2, 2), (2, 2)), deconv2=((4, 6), (4, 6)), deconv3=((4, 4), (4, 4))),
    0.5: dict(conv1=((12, 12), (2, 3)), conv2=(4, 4), conv3=(2, 2),
              deconv1=((2, 2), (2, 2)), deconv2=((2, 3), (2, 3)), deconv3=((4, 4), (4, 4))),
}


def _same(kernel):
    """Padding that keeps a stride-1 convolution's size (odd and even kernels)."""
    kh, kw = kernel
    return nn.ZeroPad2d(((kw - 1) // 2, kw // 2, (kh - 1) // 2, kh // 2))


class Table1Net(nn.Module):
    def __init__(self, classes=3, scale=0.5, width=1.0):
        super().__init__()
        if scale not in TABLE1:
            raise ValueError(f"scale {scale} not in {sorted(TABLE1)}")
        t = TABLE1[scale]
        f1, f2, f3 = (max(4, int(round(n * width))) for n in (256, 196, 128))
        (k1, s1) = t["conv1"]
        # The stride-s1 convolution with a kernel larger than its stride: pad so that the output is
        # exactly the input divided by the stride.
        self.pad1 = nn.ZeroPad2d(((k1[1] - s1[1]) // 2, (k1[1] - s1[1] + 1) // 2,
                                  (k1[0] - s1[0]) // 2, (k1[0] - s1[0] + 1) // 2))
        self.conv1 = nn.Conv2d(1, f1, k1, stride=s1)
        self.pad2, self.conv2 = _same(t["conv2"]), nn.Conv2d(f1, f2, t["conv2"])
        self.pad3, self.conv3 = _same(t["conv3"]), nn.Conv2d(f2, f3, t["conv3"])
        self.pool = nn.MaxPool2d(2, 2)
        self.deconv1 = nn.ConvTranspose2d(f3, f2, *t["deconv1"])
        self.deconv2 = nn.ConvTranspose2d(f2, f1, *t["deconv2"])
        self.deconv3 = nn.ConvTranspose2d(f1, classes, *t["deconv3"])
        self.relu = nn.ReLU()
        self.stride = (s1[0] * 8, s1[1] * 8)

    def forward(self, x):
        x = self.pool(self.relu(self.conv1(self.pad1(x))))
        x = self.pool(self.relu(self.conv2(self.pad2(x))))
        x = self.pool(self.relu(self.conv3(self.pad3(x))))
        x = self.relu(self.deconv1(x))
        x = self.relu(self.deconv2(x))
        return torch.softmax(self.deconv3(x), dim=1)

    def logits(self, x):
        x = self.pool(self.relu(self.conv1(self.pad1(x))))
        x = self.pool(self.relu(self.conv2(self.pad2(x))))
        x = self.pool(self.relu(self.conv3(self.pad3(x))))
        x = self.relu(self.deconv1(x))
        x = self.relu(self.deconv2(x))
        return self.deconv3(x)


class SkyNet(nn.Module):
    """Three stride-2 stages down, three up with skip connections; stride 8."""

    def __init__(self, classes=2, width=16):
        super().__init__()
        w = width

        def block(cin, cout, stride):
            return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1), nn.BatchNorm2d(cout), nn.ReLU())

        self.d1, self.d2, self.d3 = block(1, w, 2), block(w, 2 * w, 2), block(2 * w, 4 * w, 2)
        self.u3 = nn.ConvTranspose2d(4 * w, 2 * w, 2, 2)
        self.u2 = nn.ConvTranspose2d(2 * w, w, 2, 2)
        self.u1 = nn.ConvTranspose2d(w, w, 2, 2)
        self.head = nn.Conv2d(w, classes, 3, 1, 1)
        self.relu = nn.ReLU()
        self.stride = (8, 8)

    def logits(self, x):
        a = self.d1(x)
        b = self.d2(a)
        c = self.d3(b)
        y = self.relu(self.u3(c) + b)
        y = self.relu(self.u2(y) + a)
        y = self.relu(self.u1(y))
        return self.head(y)

    def forward(self, x):
        return torch.softmax(self.logits(x), dim=1)


def export_onnx(model, path, height, width):
    """ONNX (opset 11) with input 'image' [1, 1, H, W] and output 'probabilities' [1, C, H, W]."""
    model.eval()
    dummy = torch.zeros(1, 1, height, width)
    torch.onnx.export(model, dummy, path, input_names=["image"], output_names=["probabilities"],
                      opset_version=11, do_constant_folding=True)
