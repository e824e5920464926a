"""Error messages never print raw bytes from a file: invalid UTF-8 and control bytes are
written \\xNN (docs/conventions.md, "Exit codes")."""
import json
import os
import subprocess

import pytest

from conftest import STATIC_CAMERA, SQUARE_OBJ, VKPICK

RAW = [b"\xad", b"\x1b", b"\x9b", b"\x00"]  # a stray byte, ESC, a lone C1 byte, NUL


def run_bytes(*args):
    """stderr as bytes: a raw byte must not be hidden by a decoder."""
    proc = subprocess.run([VKPICK, *map(str, args)], capture_output=True, timeout=120,
                          stdin=subprocess.DEVNULL, env=dict(os.environ))
    return proc.returncode, proc.stderr


def info_refusal(tmp_path, name, data):
    """vkpick info's stderr on a file named `name` holding `data`, which it must refuse as bad
    input (exit 2)."""
    mesh = tmp_path / name
    mesh.write_bytes(data)
    code, err = run_bytes("info", "--mesh", mesh)
    assert code == 2, err
    return err


def check_escaped(err, *escapes):
    assert err.startswith(b"vkpick: error: "), err
    assert err.count(b"\n") == 1 and err.endswith(b"\n"), err  # one line
    body = err[:-1]
    for b in body:
        assert 0x20 <= b < 0x7F, (err, hex(b))  # these messages quote only ASCII-escaped bytes
    for e in escapes:
        assert e.encode() in body, (err, e)


def test_obj_face_with_a_raw_byte(tmp_path):
    err = info_refusal(tmp_path, "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \xad\n")
    check_escaped(err, "m.obj:4:", "'\\xAD'")


def test_obj_statement_with_terminal_controls(tmp_path):
    err = info_refusal(tmp_path, "m.obj", b"\x1b[2J\x9b1m 1 2 3\n")
    check_escaped(err, "m.obj:1:", "\\x1B[2J\\x9B1m")


@pytest.mark.parametrize("raw", RAW)
def test_ply_header_keyword(tmp_path, raw):
    err = info_refusal(tmp_path, "m.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float" + raw + b" x\nend_header\n")
    check_escaped(err, "header line 4", "\\x%02X" % raw[0])


def test_ply_element_name(tmp_path):
    err = info_refusal(tmp_path, "m.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                            b"property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                            b"element \xad\x1b 1000000\nproperty uchar q\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    check_escaped(err, "element '\\xAD\\x1B' declares 1000000")


def test_ascii_stl_solid(tmp_path):
    err = info_refusal(tmp_path, "m.stl", b"solid a\nfacet normal 0 0 1\n outer loop\n vertex 0 0 \xad1\n")
    check_escaped(err, "'\\xAD1'")


def test_gltf_parse_error(tmp_path):
    err = info_refusal(tmp_path, "m.gltf", b'{"asset": {"version": "2.0"}, \xad\x1b}')
    assert b"\xad" not in err and b"\x1b" not in err, err
    assert err.startswith(b"vkpick: error: ") and err.count(b"\n") == 1, err


@pytest.mark.parametrize("text,escape", [
    (b'{"eye": [0, 0, 0], "at": [0, 0, -1], "width": 10, "height": 10, "fovy_deg": 60, "near": 1, "far": 9, "x": "\xad"}', "\\xAD"),
    (b'{"eye": [0, 0, 0], "at": \xad\x1b}', "\\xAD"),
    (b'{"eye\\u001b[2J": 1}', "\\x1B[2J"),
    (b'{"a\\u0007": 1, "a\\u0007": 2}', "\\x07"),
])
def test_camera_file(tmp_path, text, escape):
    mesh = tmp_path / "square.obj"
    mesh.write_text(SQUARE_OBJ)
    cam = tmp_path / "cam.json"
    cam.write_bytes(text)
    code, err = run_bytes("pick", "--mesh", mesh, "--camera", cam, "--pixel", "1,1")
    assert code == 2
    check_escaped(err, "cam.json", escape)


def test_valid_utf8_names_are_kept(tmp_path):
    """Only invalid or controlling bytes are escaped: text in other scripts stays readable."""
    mesh = tmp_path / "m.obj"
    mesh.write_bytes("v 0 0 0\nw\u00fcrfel 1 2\n".encode())
    code, err = run_bytes("info", "--mesh", mesh)
    assert code == 2 and "'w\u00fcrfel'".encode() in err, err
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(dict(STATIC_CAMERA, **{"\u00e9": 1})))
    (tmp_path / "square.obj").write_text(SQUARE_OBJ)
    code, err = run_bytes("pick", "--mesh", tmp_path / "square.obj", "--camera", cam, "--pixel", "1,1")
    assert code == 2 and "\u00e9".encode() in err, err
