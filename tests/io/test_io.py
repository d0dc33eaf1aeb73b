"""Files: atomic writes, PNG encodings, PLY round trip and bad PLY input (plyfile)."""

import warnings

import cv2
import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.io.atomic import staged_output, write_bytes_atomic
from bumperlab.io.images import (depth_to_mm16, disparity_to_u16, encode_png, read_grey,
                                 unit_to_u8, write_png)
from bumperlab.io.pointcloud import ply_bytes, read_cloud, read_ply_points, write_ply


def test_staged_output_moves_everything_on_success(tmp_path):
    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "a").mkdir()
        (stage / "a" / "x.txt").write_text("1")
        assert not out.exists()
    assert (out / "a" / "x.txt").read_text() == "1"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_staged_output_leaves_nothing_on_failure(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "half.txt").write_text("half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_replaces(tmp_path):
    p = tmp_path / "f.bin"
    write_bytes_atomic(p, b"one")
    write_bytes_atomic(p, b"two")
    assert p.read_bytes() == b"two" and len(list(tmp_path.iterdir())) == 1


def test_depth_mm16_and_zero_for_no_return():
    d = np.array([[1.2341, np.nan], [70.0, 0.0004]])
    mm = depth_to_mm16(d)
    assert mm.dtype == np.uint16
    assert mm.tolist() == [[1234, 0], [0, 0]]


def test_png_round_trip_16bit(tmp_path):
    img = (np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000)
    write_png(tmp_path / "d.png", img)
    back = cv2.imread(str(tmp_path / "d.png"), cv2.IMREAD_UNCHANGED)
    assert back.dtype == np.uint16 and np.array_equal(back, img)
    assert encode_png(img) == encode_png(img.copy())  # deterministic bytes


def test_unit_and_disparity_encodings():
    assert unit_to_u8(np.array([[0.0, 0.5, 2.0, np.nan]])).tolist() == [[0, 128, 255, 0]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # 255·inf used to warn of an overflow
        assert unit_to_u8(np.array([np.inf, -np.inf, -3.0])).tolist() == [255, 0, 0]
    assert disparity_to_u16(np.array([[1.5, np.nan, -1.0]])).tolist() == [[384, 0, 0]]


def test_read_grey_wrong_size(tmp_path):
    write_png(tmp_path / "i.png", np.zeros((10, 20), np.uint8))
    assert read_grey(tmp_path / "i.png").shape == (10, 20)
    with pytest.raises(InputError, match=r"i.png: image is 20x10, expected 640x480"):
        read_grey(tmp_path / "i.png", shape=(480, 640))
    (tmp_path / "junk.png").write_bytes(b"not an image")
    with pytest.raises(InputError, match="not a readable image"):
        read_grey(tmp_path / "junk.png")


def test_ply_round_trip(tmp_path):
    pts = np.random.default_rng(0).normal(size=(100, 3))
    write_ply(tmp_path / "p.ply", pts, colors=np.full((100, 3), 7, np.uint8))
    back = read_ply_points(tmp_path / "p.ply")
    assert np.allclose(back, pts, atol=1e-6)


def test_ply_ascii(tmp_path):
    (tmp_path / "a.ply").write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n"
                                    "1 2 3\n4 5 6\n")
    assert read_ply_points(tmp_path / "a.ply").tolist() == [[1, 2, 3], [4, 5, 6]]


def test_ply_truncated_and_nan(tmp_path):
    data = ply_bytes(np.ones((10, 3)))
    (tmp_path / "t.ply").write_bytes(data[:-7])
    with pytest.raises(InputError, match=r"t.ply: not a readable PLY file \(element 'vertex': "
                                         r"row 9: .*early end-of-file\)$"):
        read_ply_points(tmp_path / "t.ply")
    # written by another program (write_ply refuses NaN): kept raw, dropped by read_cloud
    (tmp_path / "n.ply").write_text("ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n"
                                    + "1 1 1\n" * 3 + "1 nan 1\n2 2 2\n")
    assert np.isnan(read_ply_points(tmp_path / "n.ply")[3, 1])
    assert read_cloud(tmp_path / "n.ply").tolist() == [[1, 1, 1]] * 3 + [[2, 2, 2]]
    (tmp_path / "x.ply").write_text("hello")
    with pytest.raises(InputError, match="not a PLY"):
        read_ply_points(tmp_path / "x.ply")


def test_staged_output_replaces_an_earlier_output_whole(tmp_path):
    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "old-sensor").mkdir()
        (stage / "old-sensor" / "x.txt").write_text("old")
    with staged_output(out) as stage:
        (stage / "new.txt").write_text("new")
    assert (out / "new.txt").read_text() == "new"
    assert not (out / "old-sensor").exists()  # nothing stale survives
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


# The PLY scalar types (the original names and the sized aliases), as numpy codes.
_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
              "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
              "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _ply(fmt, elements):
    """PLY bytes from ``[(name, header property lines, body rows or bytes)]``: the
    header is written from the lines, the body is the bytes or ASCII rows."""
    header = ["ply", f"format {fmt} 1.0", "comment written by the test"]
    body = b""
    for name, count, props, data in elements:
        header += [f"element {name} {count}"] + [f"property {p}" for p in props]
        body += data if isinstance(data, bytes) else "".join(r + "\n" for r in data).encode()
    return ("\n".join(header + ["end_header"]) + "\n").encode() + body


@pytest.mark.parametrize("fmt", ["binary_little_endian", "binary_big_endian", "ascii"])
@pytest.mark.parametrize("ply_type", list(_PLY_TYPES))
def test_ply_reads_every_scalar_type_exactly(tmp_path, fmt, ply_type):
    dt = np.dtype(_PLY_TYPES[ply_type])
    if dt.kind in "iu":
        hi, lo = np.iinfo(dt).max, np.iinfo(dt).min
    else:
        hi, lo = dt.type(0.1), dt.type(-2.5e-3)
    xyz = np.array([[hi, lo, 7], [lo, 1, hi]], dtype=dt)
    # A one-byte property before x shifts every coordinate off its alignment.
    order = {"binary_big_endian": ">"}.get(fmt, "<")
    rec = np.zeros(2, dtype=[("flag", "u1")] + [(c, order + dt.str[1:]) for c in "xyz"])
    rec["flag"] = 9
    for i, c in enumerate("xyz"):
        rec[c] = xyz[:, i]
    rows = [f"9 {' '.join(repr(v.item()) for v in p)}" for p in xyz]
    props = ["uchar flag"] + [f"{ply_type} {c}" for c in "xyz"]
    data = rows if fmt == "ascii" else rec.tobytes()
    (tmp_path / "t.ply").write_bytes(_ply(fmt, [("vertex", 2, props, data)]))
    back = read_ply_points(tmp_path / "t.ply")
    assert back.dtype == np.float64
    assert back.tolist() == xyz.astype(np.float64).tolist()


def test_ply_skips_the_elements_before_the_vertices(tmp_path):
    # Binary: a fixed-size element first (its records are 5 bytes each).
    cams = np.array([(1.5, 2), (3.5, 4), (5.5, 6)], dtype=[("a", "<f4"), ("b", "u1")])
    verts = np.array([(1.0, 2.0, 3.0), (-4.0, 5.0, 6.5)],
                     dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
    (tmp_path / "b.ply").write_bytes(_ply("binary_little_endian", [
        ("camera", 3, ["float a", "uchar b"], cams.tobytes()),
        ("vertex", 2, ["float x", "float y", "float z"], verts.tobytes())]))
    assert read_ply_points(tmp_path / "b.ply").tolist() == [[1, 2, 3], [-4, 5, 6.5]]
    # ASCII: one instance a line, so even a face list before the vertices.
    (tmp_path / "a.ply").write_bytes(_ply("ascii", [
        ("face", 2, ["list uchar int vertex_indices"], ["3 0 1 2", "4 0 1 2 3"]),
        ("vertex", 2, ["float x", "float y", "float z"], ["1 2 3", "-4 5 6.5"])]))
    assert read_ply_points(tmp_path / "a.ply").tolist() == [[1, 2, 3], [-4, 5, 6.5]]


def test_ply_reads_list_properties_anywhere(tmp_path):
    # plyfile walks list properties, so a face list before the vertices and a
    # list inside the vertex element (which the old codec refused) are read
    faces = np.array([(3, (0, 1, 2))], dtype=[("n", "u1"), ("i", "<i4", (3,))])
    (tmp_path / "f.ply").write_bytes(_ply("binary_little_endian", [
        ("face", 1, ["list uchar int vertex_indices"], faces.tobytes()),
        ("vertex", 1, ["float x", "float y", "float z"],
         np.array([1.5, 2, 3], "<f4").tobytes())]))
    assert read_ply_points(tmp_path / "f.ply").tolist() == [[1.5, 2, 3]]
    (tmp_path / "l.ply").write_bytes(_ply("ascii", [
        ("vertex", 1, ["list uchar int idx", "float x", "float y", "float z"],
         ["3 1 2 3 4 5 6"])]))
    assert read_ply_points(tmp_path / "l.ply").tolist() == [[4, 5, 6]]


@pytest.mark.parametrize("line,message", [
    ("element vertex ten", "line 3: expected integer count"),
    ("element vertex", "line 3: expected \"element {name} {count}\""),
    ("element vertex -1", "negative dimensions"),
    ("property", "line 7: bad 'property' line"),
    ("property int64 w", "line 7: field type 'int64' not in"),
    ("property float x", "two properties with same name"),
    ("end_headr", "line 7: expected one of"),
])
def test_ply_refuses_a_malformed_header_line(tmp_path, line, message):
    lines = ["ply", "format binary_little_endian 1.0", "element vertex 10", "property float x",
             "property float y", "property float z", "end_header"]
    if line.startswith("element"):
        lines[2] = line  # in place of the vertex count
    else:
        lines.insert(-1, line)
    text = "\n".join(lines) + "\n"
    (tmp_path / "h.ply").write_bytes(text.encode() + np.ones(30, "<f4").tobytes())
    with pytest.raises(InputError) as exc:
        read_ply_points(tmp_path / "h.ply")
    msg = str(exc.value)
    assert msg.startswith(f"{tmp_path / 'h.ply'}: not a readable PLY file (") and "\n" not in msg
    assert message in msg


def test_ply_with_no_vertices_and_other_edges(tmp_path):
    for fmt in ("ascii", "binary_little_endian"):
        (tmp_path / "z.ply").write_bytes(_ply(fmt, [
            ("vertex", 0, ["float x", "float y", "float z"], b"")]))
        assert read_ply_points(tmp_path / "z.ply").shape == (0, 3)
        with pytest.raises(InputError, match=r"z.ply: no points$"):
            read_cloud(tmp_path / "z.ply")
    write_ply(tmp_path / "m.ply", np.zeros((0, 3)), faces=np.zeros((0, 3)))
    assert read_ply_points(tmp_path / "m.ply").shape == (0, 3)
    # A header written with CRLF line ends reads as the same file.
    crlf = ply_bytes(np.array([[1.0, 2, 3]]))
    head, body = crlf.split(b"end_header\n")
    (tmp_path / "c.ply").write_bytes(head.replace(b"\n", b"\r\n") + b"end_header\r\n" + body)
    assert read_ply_points(tmp_path / "c.ply").tolist() == [[1, 2, 3]]
    with pytest.raises(InputError, match=r"gone.ply: no such file$"):
        read_ply_points(tmp_path / "gone.ply")
    (tmp_path / "a.ply").write_bytes(_ply("ascii", [
        ("vertex", 2, ["float x", "float y", "float z"], ["0 0 0", "1 1"])]))
    with pytest.raises(InputError, match=r"a.ply: not a readable PLY file \(element 'vertex': "
                                         r"row 1: property 'z': early end-of-line\)$"):
        read_ply_points(tmp_path / "a.ply")
    (tmp_path / "e.ply").write_bytes(_ply("ascii", [("face", 0, ["uchar n"], b"")]))
    with pytest.raises(InputError, match=r"e.ply: PLY has no vertex element"):
        read_ply_points(tmp_path / "e.ply")
    (tmp_path / "w.ply").write_bytes(_ply("ascii", [("vertex", 1, ["float x", "float y"],
                                                     ["1 2"])]))
    with pytest.raises(InputError, match=r"w.ply: PLY vertices have no x, y, z properties$"):
        read_ply_points(tmp_path / "w.ply")


def test_read_grey_refuses_16_bit_and_reports_each_fault_in_one_line(tmp_path, capfd):
    write_png(tmp_path / "depth.png", np.full((4, 5), 1234, np.uint16))
    with pytest.raises(InputError, match=r"depth.png: a 16-bit image \(uint16\), "
                                         r"expected an 8-bit image$"):
        read_grey(tmp_path / "depth.png")
    with pytest.raises(InputError, match=r"missing.png: no such file$"):
        read_grey(tmp_path / "missing.png")
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(InputError, match=r"empty.png: empty file"):
        read_grey(tmp_path / "empty.png")
    good = encode_png(np.arange(20, dtype=np.uint8).reshape(4, 5))
    (tmp_path / "cut.png").write_bytes(good[:40])
    bad = bytearray(good)
    bad[good.index(b"IDAT") + 6] ^= 0xFF  # a corrupt compressed stream
    (tmp_path / "crc.png").write_bytes(bytes(bad))
    for name in ("cut.png", "crc.png"):
        with pytest.raises(InputError, match=rf"{name}: not a readable image$"):
            read_grey(tmp_path / name)
    # Neither OpenCV's warnings nor libpng's errors reach the terminal.
    assert capfd.readouterr().err == ""


def test_read_grey_converts_colour(tmp_path):
    bgr = np.zeros((3, 4, 3), np.uint8)
    bgr[..., 1] = 200
    cv2.imwrite(str(tmp_path / "c.png"), bgr)
    assert read_grey(tmp_path / "c.png").tolist() == cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY).tolist()


def test_discard_stages_removes_a_stage_an_interrupt_left(tmp_path):
    # an interrupt between the stage's creation and the caller's `with` is not
    # seen by staged_output; the CLI's interrupt path removes what is left
    from bumperlab.io.atomic import discard_stages, staged_output

    gen = staged_output(tmp_path / "out")
    stage = gen.__enter__()
    assert stage.is_dir() and stage.name.endswith(".partial")
    discard_stages()
    assert not stage.exists() and sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("value, why", [(np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf"),
                                        (1e39, "1e+39, beyond float32's range")])
def test_write_ply_refuses_what_read_ply_points_refuses(tmp_path, value, why):
    p = tmp_path / "p.ply"
    write_ply(p, np.zeros((2, 3)))
    before = p.read_bytes()
    pts = np.ones((6, 3))
    pts[4, 2] = value
    pts[5, 0] = np.nan
    with pytest.raises(InputError) as exc:
        write_ply(p, pts)
    # the file and the first bad point, as the reader names them
    assert str(exc.value) == (f"{p}: point 4 has a NaN or infinite coordinate "
                              f"(1.0, 1.0, {why}); a PLY holds finite points only")
    assert p.read_bytes() == before and [x.name for x in tmp_path.iterdir()] == ["p.ply"]
    with pytest.raises(InputError, match=r"^<points>: point 4 "):
        ply_bytes(pts)
    # what float32 holds is written and read back
    pts[4, 2], pts[5, 0] = 3.0e38, -2.5
    write_ply(p, pts)
    assert np.array_equal(read_ply_points(p), pts.astype(np.float32).astype(float))


def test_staged_output_refuses_a_folder_it_cannot_make_one_line(tmp_path, monkeypatch):
    from pathlib import Path

    out = tmp_path / "a" / "b" / "out"
    real_mkdir = Path.mkdir

    def mkdir(self, *args, **kwargs):
        if self.name.endswith(".partial"):
            raise PermissionError(13, "Permission denied", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", mkdir)
    with pytest.raises(InputError) as exc:
        with staged_output(out):
            raise AssertionError("not reached")
    assert str(exc.value) == (f"{out}: --out cannot be written: cannot make a folder in "
                              f"{out.parent} (Permission denied)")
    # the folders it made on the way are gone too
    assert list(tmp_path.iterdir()) == []


def test_staged_output_removes_the_folders_it_made_on_failure(tmp_path):
    (tmp_path / "a").mkdir()
    with pytest.raises(RuntimeError):
        with staged_output(tmp_path / "a" / "b" / "c" / "out"):
            raise RuntimeError("boom")
    assert [x.name for x in tmp_path.rglob("*")] == ["a"]
    with staged_output(tmp_path / "a" / "b" / "out") as stage:
        (stage / "f").write_text("1")
    assert (tmp_path / "a" / "b" / "out" / "f").read_text() == "1"


# -- the small helpers: input bytes, text and JSON writes, calibration data -------
def test_read_input_bytes_returns_the_bytes_or_one_line(tmp_path):
    from bumperlab.io import read_input_bytes

    data = bytes(range(256)) * 3
    (tmp_path / "f.bin").write_bytes(data)
    assert read_input_bytes(tmp_path / "f.bin") == data
    assert read_input_bytes(str(tmp_path / "f.bin")) == data
    with pytest.raises(InputError, match=r"^\S*nope\.bin: no such file$"):
        read_input_bytes(tmp_path / "nope.bin")
    with pytest.raises(InputError, match=r"^\S*: cannot read the file \(Is a directory\)$"):
        read_input_bytes(tmp_path)


def test_write_text_atomic_is_utf8_with_open_permissions(tmp_path):
    import os

    from bumperlab.io.atomic import write_text_atomic

    p = tmp_path / "sub" / "t.txt"
    assert write_text_atomic(p, "σ_Z = 1.43e-3·Z² m\n") == p
    assert p.read_bytes() == "σ_Z = 1.43e-3·Z² m\n".encode("utf-8")
    umask = os.umask(0)
    os.umask(umask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~umask
    assert [x.name for x in p.parent.iterdir()] == ["t.txt"]   # no temporary left


def test_json_dumps_keeps_insertion_order_and_refuses_nan():
    from bumperlab.io.atomic import json_dumps

    assert json_dumps({"b": 1, "a": [0.5, None]}) == (
        '{\n  "b": 1,\n  "a": [\n    0.5,\n    null\n  ]\n}\n')
    with pytest.raises(ValueError):
        json_dumps({"fpr": float("nan")})


def test_calibration_dict_is_plain_data_with_kind_and_pose():
    from types import SimpleNamespace

    import yaml

    from bumperlab.io.calibration import calibration_dict

    T = np.eye(4)
    T[:3, 3] = (0.5, -0.1, 0.9)
    sensor = SimpleNamespace(kind="tof", T_vehicle_sensor=T, calibration=lambda: {
        "fx": np.float32(2.5), "size": np.array([176, 144]),
        "nested": {3: (np.int64(7), np.bool_(True))}})
    out = calibration_dict({"front": sensor})
    assert out["version"] == 1 and list(out["sensors"]) == ["front"]
    entry = out["sensors"]["front"]
    assert entry["kind"] == "tof"
    assert entry["T_vehicle_sensor"][0] == [1.0, 0.0, 0.0, 0.5]
    assert entry["T_vehicle_sensor"][2][3] == 0.9
    assert entry["fx"] == 2.5 and type(entry["fx"]) is float
    assert entry["size"] == [176, 144] and type(entry["size"][0]) is int
    assert entry["nested"] == {"3": [7, True]} and type(entry["nested"]["3"][1]) is bool
    assert yaml.safe_load(yaml.safe_dump(out)) == out   # safe_dump refuses numpy types


def test_write_resolved_scenario_round_trips(tmp_path):
    from bumperlab.io.outputs import write_resolved_scenario
    from bumperlab.scenario import load_scenario, parse_scenario

    sc = parse_scenario({"version": 1, "name": "rt", "seed": 4, "rig": {"distance_m": 3.5},
                         "sensors": [{"kind": "tof"}]})
    write_resolved_scenario(tmp_path, sc)
    again = load_scenario(tmp_path / "scenario.resolved.yaml")
    # every default filled in, the sensor's effective name included
    assert again.sensors[0].name == "tof"
    assert again.model_dump(exclude={"sensors"}) == sc.model_dump(exclude={"sensors"})
    assert again.rig.distance_m == 3.5 and again.seed == 4


def test_ply_bytes_layout_is_pinned():
    # the bytes render/detect wrote before plyfile wrote them: same seed, same files
    pts = np.array([[1.0, -2.0, 3.5], [0.25, 0.0, -1.0], [4.0, 5.0, 6.0]])
    faces = np.array([[0, 1, 2]])
    colors = np.array([[1, 2, 3], [4, 5, 6], [7, 8, 9]], np.uint8)
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\n")
    assert ply_bytes(pts, faces=faces) == (
        (head + "element face 1\nproperty list uchar int vertex_indices\nend_header\n").encode()
        + pts.astype("<f4").tobytes() + b"\x03" + faces.astype("<i4").tobytes())
    rec = np.zeros(3, [("p", "<f4", (3,)), ("c", "u1", (3,))])
    rec["p"], rec["c"] = pts, colors
    assert ply_bytes(pts, colors=colors) == (
        (head + "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n")
        .encode() + rec.tobytes())
