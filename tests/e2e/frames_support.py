"""Helpers of the `vkpick frames` tests: a PNG reader (zlib and CRC checks, every filter
type), the view frame computed by hand, and small scenes."""
import math
import struct
import zlib

import numpy as np

HIT_DTYPE = np.dtype([("t", "<f4"), ("prim", "<i4"), ("a", "<f4"), ("b", "<f4")])


def read_png(path):
    """(width, height, bit_depth, colour_type, pixels as a uint8/uint16 array (h, w, c))."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    at, idat, ihdr, end = 8, b"", None, False
    while at < len(data):
        (length,) = struct.unpack(">I", data[at:at + 4])
        kind = data[at + 4:at + 8]
        body = data[at + 8:at + 8 + length]
        (crc,) = struct.unpack(">I", data[at + 8 + length:at + 12 + length])
        assert zlib.crc32(kind + body) == crc, f"bad CRC in {kind!r} chunk"
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            end = True
        at += 12 + length
    assert ihdr and end and at == len(data)
    w, h, depth, colour, _, _, interlace = ihdr
    assert interlace == 0
    channels = {0: 1, 2: 3}[colour]
    bpp = channels * depth // 8
    raw = zlib.decompress(idat)
    stride = w * bpp
    assert len(raw) == h * (stride + 1)
    out = bytearray()
    prev = bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        row = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = row[i - bpp] if i >= bpp else 0
            b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
            if f == 1:
                row[i] = (row[i] + a) & 255
            elif f == 2:
                row[i] = (row[i] + b) & 255
            elif f == 3:
                row[i] = (row[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            else:
                assert f == 0, f"filter type {f}"
        out += row
        prev = row
    dtype = np.dtype(">u2") if depth == 16 else np.uint8
    pixels = np.frombuffer(bytes(out), dtype=dtype).reshape(h, w, channels)
    return w, h, depth, colour, pixels


def check_png_stream(path):
    """Chunk CRCs and the inflated size of a big PNG, without holding its pixels: (w, h)."""
    with open(path, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        inflate, size, w, h, bpp = zlib.decompressobj(), 0, 0, 0, 0
        while True:
            length, kind = struct.unpack(">I4s", f.read(8))
            body = f.read(length)
            (crc,) = struct.unpack(">I", f.read(4))
            assert zlib.crc32(kind + body) == crc, f"bad CRC in {kind!r} chunk"
            if kind == b"IHDR":
                w, h, depth, colour = struct.unpack(">IIBB", body[:10])
                bpp = {0: 1, 2: 3}[colour] * depth // 8
            elif kind == b"IDAT":
                size += len(inflate.decompress(body))
            elif kind == b"IEND":
                break
        size += len(inflate.flush())
        assert inflate.eof and size == h * (w * bpp + 1)
        assert f.read() == b""
    return w, h


def f32(v):
    return [float(np.float32(c)) for c in v]


def view_frame(o0, o1, a0, a1, s, tau, up=(0.0, 1.0, 0.0)):
    """The conventions' view frame at tau, by hand (double precision)."""
    lam = tau / s
    eye = [(1 - lam) * p + lam * q for p, q in zip(o0, o1)]
    at = [(1 - lam) * p + lam * q for p, q in zip(a0, a1)]
    n = [e - a for e, a in zip(eye, at)]
    def cross(u, v):
        return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    def unit(v):
        length = math.sqrt(sum(c * c for c in v))
        return [c / length for c in v]
    z = unit(n)
    x = unit(cross(up, n))
    y = cross(z, x)
    dot = lambda u, v: sum(p * q for p, q in zip(u, v))
    view = [x + [-dot(x, eye)], y + [-dot(y, eye)], z + [-dot(z, eye)], [0, 0, 0, 1]]
    return {"eye": eye, "at": at, "x": x, "y": y, "z": z, "view": view}


# The room's camera panning across it, small and short so tests stay fast.
ROOM_CAMERA = {"o0": [-2.5, 1.6, 4], "o1": [2.5, 1.6, 4], "a0": [0, 0.9, -1], "a1": [0.5, 0.7, -1],
               "duration": 2, "up": [0, 1, 0], "width": 64, "height": 48,
               "frustum": {"l": -0.04, "r": 0.04, "b": -0.03, "t": 0.03, "n": 0.05, "f": 50}}
