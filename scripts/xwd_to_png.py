#!/usr/bin/env python3
"""Converts a screen dump of `xwd -root` (ZPixmap, 24/32 bits per pixel, TrueColor) into a PNG.

  xwd_to_png.py IN.xwd OUT.png [--width W] [--colors N]

--width scales the image down to W pixels wide (area interpolation); --colors N (2..256) quantises
it to an N-colour palette (k-means on a sample of the pixels) and writes an 8-bit paletted PNG,
which keeps an rviz screenshot to a few hundred KB. Exits 1 when the dump is not one this reads,
and 2 when the image is (almost) uniform: a black or empty screen is not a screenshot.
"""
import argparse
import struct
import sys
import zlib

import cv2
import numpy as np


def read_xwd(path):
    data = open(path, "rb").read()
    if len(data) < 100:
        raise ValueError("too short for an XWD header")
    # The header is 25 big-endian CARD32 (X11/XWDFile.h), then the window name, then the colour map.
    (header_size, version, pixmap_format, depth, width, height, _xoffset, byte_order, _unit, _bit_order,
     _pad, bits_per_pixel, bytes_per_line, visual_class, red_mask, green_mask, blue_mask, _bits_per_rgb,
     _cmap_entries, ncolors, *_rest) = struct.unpack(">25I", data[:100])
    if version != 7 or pixmap_format != 2:
        raise ValueError(f"XWD version {version}, format {pixmap_format}: only version 7 ZPixmap is read")
    if visual_class not in (4, 5) or depth not in (24, 32):
        raise ValueError(f"visual class {visual_class}, depth {depth}: only 24-bit TrueColor is read")
    bytes_pp = bits_per_pixel // 8  # xwd may pack 24-bit pixels in 3 bytes, the lines still padded
    if bits_per_pixel not in (24, 32) or bytes_per_line < width * bytes_pp:
        raise ValueError(f"{bits_per_pixel} bits per pixel, {bytes_per_line} bytes per line for {width} pixels")
    offset = header_size + ncolors * 12
    if len(data) < offset + height * bytes_per_line:
        raise ValueError("truncated pixel data")
    rows = np.frombuffer(data, np.uint8, height * bytes_per_line, offset).reshape(height, bytes_per_line)
    px = rows[:, : width * bytes_pp].reshape(height, width, bytes_pp)
    # Pixel values as integers in the dump's byte order, then each channel by its mask.
    if bytes_pp == 4:
        value = px.view(">u4" if byte_order else "<u4")[:, :, 0].astype(np.uint32)
    else:
        b = px.astype(np.uint32)
        value = (b[:, :, 0] << 16 | b[:, :, 1] << 8 | b[:, :, 2]) if byte_order else (
            b[:, :, 2] << 16 | b[:, :, 1] << 8 | b[:, :, 0])

    def channel(mask):
        shift = (mask & -mask).bit_length() - 1
        return ((value & mask) >> shift).astype(np.uint8)

    return np.dstack([channel(blue_mask), channel(green_mask), channel(red_mask)])  # BGR, as OpenCV


def write_paletted_png(path, bgr, colors):
    """k-means palette of `colors` entries, every pixel its nearest entry; an 8-bit indexed PNG."""
    pixels = bgr.reshape(-1, 3).astype(np.float32)
    rng = np.random.default_rng(1)
    sample = pixels[rng.choice(len(pixels), min(len(pixels), 20000), replace=False)]
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 0.5)
    cv2.setRNGSeed(1)
    _, _, centres = cv2.kmeans(sample, colors, None, criteria, 1, cv2.KMEANS_PP_CENTERS)
    # The nearest centre of each colour at 6 bits a channel (a lookup table), then of every pixel.
    levels = (np.arange(64, dtype=np.float32) * 4 + 2)
    grid = np.stack(np.meshgrid(levels, levels, levels, indexing="ij"), -1).reshape(-1, 3)
    c2 = (centres ** 2).sum(1)
    lut = np.empty(len(grid), np.uint8)
    for s in range(0, len(grid), 32768):
        g = grid[s:s + 32768]
        lut[s:s + 32768] = np.argmin(c2[None, :] - 2.0 * g @ centres.T, axis=1)
    q = bgr.reshape(-1, 3).astype(np.int32) >> 2
    index = lut[(q[:, 0] << 12) | (q[:, 1] << 6) | q[:, 2]]
    h, w = bgr.shape[:2]
    palette = np.clip(np.rint(centres[:, ::-1]), 0, 255).astype(np.uint8)  # RGB

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    raw = np.hstack([np.zeros((h, 1), np.uint8), index.reshape(h, w)]).tobytes()  # filter 0 per row
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 3, 0, 0, 0)))
        f.write(chunk(b"PLTE", palette.tobytes()))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("xwd")
    ap.add_argument("png")
    ap.add_argument("--width", type=int, default=0, help="scale down to this width [px] (0: as captured)")
    ap.add_argument("--colors", type=int, default=0, help="palette size 2..256 (0: full colour)")
    args = ap.parse_args()
    try:
        img = read_xwd(args.xwd)
    except (OSError, ValueError) as e:
        print(f"xwd_to_png: {args.xwd}: {e}", file=sys.stderr)
        return 1
    if float(img.std()) < 2.0:
        print(f"xwd_to_png: {args.xwd}: the screen is uniform (mean {img.mean():.0f}): nothing was drawn",
              file=sys.stderr)
        return 2
    if 0 < args.width < img.shape[1]:
        h = round(img.shape[0] * args.width / img.shape[1])
        img = cv2.resize(img, (args.width, h), interpolation=cv2.INTER_AREA)
    if 2 <= args.colors <= 256:
        write_paletted_png(args.png, img, args.colors)
    elif not cv2.imwrite(args.png, img, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        print(f"xwd_to_png: cannot write {args.png}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
