"""Segmentation networks of planetary_perception (PyTorch, exported to ONNX for OpenCV dnn).

- Table1Net: the fully convolutional network of the tube-localization paper's Table 1 (three
  convolutions, each followed by 2x2 max-pooling, three deconvolutions), with the kernel sizes and
  strides of the paper at full resolution (2448x2048) or halved, plus (optional) two FCN skip
  connections and a context block at the bottleneck. Greyscale input, per-pixel softmax over its classes.
- UNet: a small U-Net for sky / terrain (DeepLab is too big to train here), and an alternative to
  Table1Net for rock / sand / tube (train_segmentation.py --arch unet).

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
    def __init__(self, classes=3, scale=0.5, width=1.0, skips=True, context=True, dilations=(2,), refine=0):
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
        # FCN skips (Long et al., the paper's [7]): pool2 into deconv1's output (same size and
        # filters), and pool1 scored to the classes and upsampled by conv1's stride x 2 into the
        # logits, so that a 9-pixel tube survives the 1/16 x 1/24 bottleneck.
        self.skips = skips
        if skips:
            self.skip2 = nn.Conv2d(f2, f2, 1)
            self.skip1 = nn.ConvTranspose2d(f1, classes, (2 * s1[0], 2 * s1[1]), (2 * s1[0], 2 * s1[1]))
        # Context at the bottleneck (a 3x3 convolution, then one dilated 3x3 per entry of
        # `dilations`, added to pool3): Table 1's receptive field (about 50 x 70 input pixels) is
        # smaller than a large rock, whose lit top then reads as sand, and too short to tell a tube
        # from a streak of sand.
        self.context = context
        if context:
            self.ctx = nn.ModuleList([nn.Conv2d(f3, f3, 3, padding=1)] +
                                     [nn.Conv2d(f3, f3, 3, padding=d, dilation=d) for d in dilations])
        # Full-resolution refinement (`refine` filters, 0: none): the deconvolutions paint 4x6-pixel
        # cells at best, coarser than a tube's width and a rock's outline; two 3x3 convolutions on
        # the image and one 3x3 on them with the coarse logits redraw the edges (a residual on the
        # logits; at 4 filters about 370 multiply-adds per pixel, 28 % more inference time).
        self.refine = refine
        if refine:
            self.fine = nn.Sequential(nn.Conv2d(1, refine, 3, padding=1), nn.ReLU(),
                                      nn.Conv2d(refine, refine, 3, padding=1), nn.ReLU())
            self.head = nn.Conv2d(refine + classes, classes, 3, padding=1)
        # Per-class logit offsets added before the softmax at export (the prior correction of a
        # network trained with 1 / N_k weights); zero while training.
        self.register_buffer("prior", torch.zeros(1, classes, 1, 1))

    def logits(self, x):
        p1 = self.pool(self.relu(self.conv1(self.pad1(x))))
        p2 = self.pool(self.relu(self.conv2(self.pad2(p1))))
        p3 = self.pool(self.relu(self.conv3(self.pad3(p2))))
        if self.context:
            c = p3
            for conv in self.ctx:
                c = self.relu(conv(c))
            p3 = p3 + c
        y = self.relu(self.deconv1(p3))
        if self.skips:
            y = y + self.skip2(p2)
        y = self.deconv3(self.relu(self.deconv2(y)))
        if self.skips:
            y = y + self.skip1(p1)
        if self.refine:
            y = y + self.head(torch.cat([y, self.fine(x)], 1))
        return y

    def forward(self, x):
        return torch.softmax(self.logits(x) + self.prior, dim=1)


class UNet(nn.Module):
    """A small U-Net: five stride-2 stages down (a receptive field that sees the sky above the
    ground, or a whole large rock), five up with skip connections; stride 32."""

    def __init__(self, classes=2, width=16, stages=5, full_res=False):
        super().__init__()

        # No batch normalisation: the augmented training crops and the plain validation images
        # have different statistics, and running BN statistics made validation swing.
        def block(cin, cout, stride):
            return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1), nn.ReLU(), nn.Conv2d(cout, cout, 3, 1, 1), nn.ReLU())

        widths = [min(width * 2 ** i, width * 4) for i in range(stages)]
        self.down = nn.ModuleList(block(cin, cout, 2) for cin, cout in zip([1] + widths[:-1], widths))
        # Up k takes stage k + 1's features to stage k's size and channels.
        self.up = nn.ModuleList(nn.ConvTranspose2d(widths[k + 1], widths[k], 2, 2) for k in range(stages - 1))
        self.last = nn.ConvTranspose2d(widths[0], width, 2, 2)
        # The first stage works at half resolution: a tube 4 to 8 pixels wide, or a rock's outline,
        # is drawn from 2x2-pixel cells. With `full_res`, a 3x3 convolution of the image itself joins
        # the last upsampling, so that the head sees the image's own edges.
        self.full = nn.Sequential(nn.Conv2d(1, width, 3, 1, 1), nn.ReLU()) if full_res else None
        self.head = nn.Conv2d(width, classes, 3, 1, 1)
        self.relu = nn.ReLU()
        self.stride = (2 ** stages, 2 ** stages)
        self.register_buffer("prior", torch.zeros(1, classes, 1, 1))

    def logits(self, x):
        image, skips = x, []
        for d in self.down:
            x = d(x)
            skips.append(x)
        y = skips[-1]
        for k in reversed(range(len(self.up))):
            y = self.relu(self.up[k](y) + skips[k])
        y = self.last(y)
        if self.full is not None:
            y = y + self.full(image)
        return self.head(self.relu(y))

    def forward(self, x):
        return torch.softmax(self.logits(x) + self.prior, dim=1)


def export_onnx(model, path, height, width):
    """ONNX (opset 11) with input 'image' [1, 1, H, W] and output 'probabilities' [1, C, H, W]."""
    model.eval()
    dummy = torch.zeros(1, 1, height, width)
    torch.onnx.export(model, dummy, path, input_names=["image"], output_names=["probabilities"],
                      opset_version=11, do_constant_folding=True)
