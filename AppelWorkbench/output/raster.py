"""A small rasterizer for PNG previews and pixel tests: polylines with a pen width onto a numpy image."""

import struct
import zlib

import numpy as np

from ..engine.drawing import dashed_polylines


def rasterize(drawing, dpi=100.0, layers=None, pen_scale=1.0, antialias=False):
    """Grey image (H, W) uint8, 255 = paper, 0 = ink. Each layer drawn with its stroke width, and
    its dash pattern when it has one (as the SVG and the plot draw it).

    antialias=False: every pixel is paper or ink (its centre within the pen: an ink mask for pixel
    tests), pens at least one pixel wide. antialias=True: each pixel is as dark as the share of it
    the pen covers (the previews: a 0.6 px plus sign reads as light as it will plot, not as a
    1 px one)."""
    px_per_mm = dpi / 25.4
    W = max(1, int(np.ceil(drawing.width_mm * px_per_mm)))
    H = max(1, int(np.ceil(drawing.height_mm * px_per_mm)))
    ink = np.zeros((H, W), dtype=np.float32 if antialias else bool)
    for layer in drawing.ordered_layers():
        if layers is not None and layer.name not in layers:
            continue
        r = 0.5 * layer.stroke_mm * px_per_mm * pen_scale
        if not antialias:
            r = max(0.5, r)
        for p in dashed_polylines(layer):
            pts = np.asarray(p, float) * px_per_mm
            pts[:, 1] = H - pts[:, 1]
            for a, b in zip(pts[:-1], pts[1:]):
                _stroke(ink, a, b, r)
    if antialias:
        return np.rint(255.0 * (1.0 - ink)).astype(np.uint8)
    img = np.full((H, W), 255, dtype=np.uint8)
    img[ink] = 0
    return img


def _cover(lo, hi, n):
    """(first index, shares) of the unit cells [k, k+1) of 0..n-1 that the interval [lo, hi] overlaps,
    each with the length it overlaps."""
    k0, k1 = max(0, int(np.floor(lo))), min(n - 1, int(np.ceil(hi)) - 1)
    if k1 < k0:
        return 0, np.zeros(0)
    k = np.arange(k0, k1 + 1)
    return k0, np.clip(np.minimum(k + 1.0, hi) - np.maximum(k, lo), 0.0, 1.0)


def _stroke(ink, a, b, r):
    H, W = ink.shape
    if a[0] == b[0] or a[1] == b[1]:
        # Axis-aligned (every plus-sign arm and square side; square caps): a rectangle, fast path.
        x_lo, x_hi = min(a[0], b[0]) - r, max(a[0], b[0]) + r
        y_lo, y_hi = min(a[1], b[1]) - r, max(a[1], b[1]) + r
        if ink.dtype == bool:
            # Pixel centres in the half-open [lo, hi): a pen of 2r px covers round(2r) rows wherever it
            # falls (closed at both ends, a 1 px pen on a pixel border took two).
            x0, x1 = int(np.ceil(x_lo - 0.5)), int(np.ceil(x_hi - 0.5)) - 1
            y0, y1 = int(np.ceil(y_lo - 0.5)), int(np.ceil(y_hi - 0.5)) - 1
            ink[max(0, y0):max(0, min(H - 1, y1) + 1), max(0, x0):max(0, min(W - 1, x1) + 1)] = True
            return
        i0, cx = _cover(x_lo, x_hi, W)
        j0, cy = _cover(y_lo, y_hi, H)
        if len(cx) and len(cy):
            win = ink[j0:j0 + len(cy), i0:i0 + len(cx)]
            np.maximum(win, np.outer(cy, cx).astype(np.float32), out=win)
        return
    d = b - a
    n = int(np.ceil(float(np.hypot(d[0], d[1])) / _PIECE_PX))
    if n > 1:
        # A long slanted stroke in pieces: the same pixels, without scanning its whole bounding box.
        pts = a + np.linspace(0.0, 1.0, n + 1)[:, None] * d
        for p, q in zip(pts[:-1], pts[1:]):
            _slanted(ink, p, q, r)
        return
    _slanted(ink, a, b, r)


_PIECE_PX = 16.0


def _slanted(ink, a, b, r):
    """Pixels whose centre lies within r of the segment ab (round caps); anti-aliased, each pixel's
    share of a band of half-width r at its centre's distance (a unit pixel taken across the band)."""
    H, W = ink.shape
    m = r + (0.5 if ink.dtype != bool else 0.0)
    x0 = int(max(0, np.floor(min(a[0], b[0]) - m)))
    x1 = int(min(W - 1, np.ceil(max(a[0], b[0]) + m)))
    y0 = int(max(0, np.floor(min(a[1], b[1]) - m)))
    y1 = int(min(H - 1, np.ceil(max(a[1], b[1]) + m)))
    if x1 < x0 or y1 < y0:
        return
    ys, xs = np.mgrid[y0:y1 + 1, x0:x1 + 1]
    px, py = xs + 0.5, ys + 0.5
    d = b - a
    L2 = float(d @ d)
    if L2 == 0:
        t = np.zeros_like(px)
    else:
        t = np.clip(((px - a[0]) * d[0] + (py - a[1]) * d[1]) / L2, 0, 1)
    qx, qy = a[0] + t * d[0], a[1] + t * d[1]
    dist2 = (px - qx) ** 2 + (py - qy) ** 2
    win = ink[y0:y1 + 1, x0:x1 + 1]
    if ink.dtype == bool:
        win |= dist2 <= r * r
        return
    dist = np.sqrt(dist2)
    share = np.clip(np.minimum(0.5, r - dist) + np.minimum(0.5, r + dist), 0.0, 1.0)
    np.maximum(win, share.astype(np.float32), out=win)


def png_bytes(img):
    """Encode a grey (H, W) or RGB (H, W, 3) uint8 image as PNG."""
    img = np.asarray(img, dtype=np.uint8)
    color = 0 if img.ndim == 2 else 2
    H, W = img.shape[:2]
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(H))

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, color, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def read_png_grey(data):
    """Decode a PNG written by png_bytes (8-bit grey or RGB, no interlace) back to an array."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, W, H, color = 8, b"", 0, 0, 0
    while pos < len(data):
        n = struct.unpack(">I", data[pos:pos + 4])[0]
        tag = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        if tag == b"IHDR":
            W, H, _, color = struct.unpack(">IIBB", body[:10])
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    ch = 1 if color == 0 else 3
    raw = zlib.decompress(idat)
    rows = [np.frombuffer(raw[y * (W * ch + 1) + 1:(y + 1) * (W * ch + 1)], dtype=np.uint8) for y in range(H)]
    img = np.stack(rows).reshape(H, W, ch)
    return img[:, :, 0] if ch == 1 else img
