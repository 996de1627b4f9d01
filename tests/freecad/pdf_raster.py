"""Test helper: a PDF page rasterised by poppler's pdftoppm, as a grey numpy image in page mm terms."""

import os
import subprocess
import tempfile

import numpy as np


def pdf_grey(path, dpi=100):
    """(image (H,W) uint8 with 255 = paper, pixels per mm) of the first page of a PDF."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["pdftoppm", "-r", str(dpi), "-gray", "-f", "1", "-l", "1", path, os.path.join(tmp, "p")],
                       check=True, stderr=subprocess.DEVNULL)
        (name,) = os.listdir(tmp)
        with open(os.path.join(tmp, name), "rb") as fh:
            return read_pgm(fh.read()), dpi / 25.4


def read_pgm(data):
    magic, w, h, maxval, rest = data.split(maxsplit=4)
    assert magic == b"P5" and int(maxval) == 255
    return np.frombuffer(rest[: int(w) * int(h)], np.uint8).reshape(int(h), int(w))


def region(img, px_per_mm, x0, y0, x1, y1, page_h):
    """The pixels of a page rectangle given in page mm with y up (TechDraw's frame)."""
    r0, r1 = int((page_h - y1) * px_per_mm), int(np.ceil((page_h - y0) * px_per_mm))
    c0, c1 = int(x0 * px_per_mm), int(np.ceil(x1 * px_per_mm))
    return img[max(r0, 0):r1, max(c0, 0):c1]


def ink_bbox(img, px_per_mm, page_h, threshold=160):
    """(x0, y0, x1, y1) page mm, y up, of the dark pixels of an image region cut at the page origin."""
    ys, xs = np.nonzero(img < threshold)
    if len(xs) == 0:
        return None
    return (xs.min() / px_per_mm, page_h - (ys.max() + 1) / px_per_mm,
            (xs.max() + 1) / px_per_mm, page_h - ys.min() / px_per_mm)
