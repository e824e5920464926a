"""Just enough NPY (format 1.0) for the tests without numpy: float32 ray arrays to write and
hit arrays to read, with their header checked exactly as numpy would see it."""
import ast
import math
import struct

HIT_DESCR = [("t", "<f4"), ("prim", "<i4"), ("a", "<f4"), ("b", "<f4")]


def save_f32(path, rows, descr="<f4"):
    """rows: a list of equal-length lists (or [] with shape (0, 6)); descr '<f4' or '<f8'."""
    cols = len(rows[0]) if rows else 6
    header = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': ({len(rows)}, {cols}), }}"
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    fmt = "<" + ("f" if descr == "<f4" else "d") * cols
    with open(path, "wb") as f:
        f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode())
        for r in rows:
            f.write(struct.pack(fmt, *r))


def save_raw(path, shape, values, descr="<f4"):
    """Any shape, flat values."""
    dims = ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "")
    header = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': ({dims}), }}"
    header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
    with open(path, "wb") as f:
        f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode())
        f.write(struct.pack("<" + ("f" if descr == "<f4" else "d") * len(values), *values))


def load_hits(path):
    """(shape, [(t, prim, a, b), ...]) of a hits NPY, checking magic, dtype and size."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x93NUMPY\x01\x00", data[:8]
    (hlen,) = struct.unpack("<H", data[8:10])
    assert (10 + hlen) % 64 == 0
    header = ast.literal_eval(data[10:10 + hlen].decode())
    assert header["descr"] == HIT_DESCR and header["fortran_order"] is False, header
    shape = header["shape"]
    n = math.prod(shape)
    body = data[10 + hlen:]
    assert len(body) == 16 * n, (len(body), n)
    return shape, [struct.unpack_from("<fiff", body, 16 * i) for i in range(n)]
