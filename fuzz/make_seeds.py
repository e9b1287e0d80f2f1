#!/usr/bin/python3
"""Writes the seed corpora fuzz/corpus/<target>/ (small valid and edge-case inputs, written here).

Usage: /usr/bin/python3 fuzz/make_seeds.py   (from anywhere; rewrites the same files, idempotent)

The study_config seeds are the repository's own config/*.yaml plus a few small files; the
pointcloud2 seeds use the byte encoding documented in fuzz_pointcloud2.cpp. Files that a run of
a fuzzer found are not seeds: crash inputs go to fuzz/regressions/<target>/ by hand.
"""
import os
import shutil
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CORPUS = os.path.join(HERE, "corpus")

TETRA_V = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TETRA_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def write(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def ply():
    # ASCII mesh with normals and labels.
    h = ("ply\nformat ascii 1.0\ncomment tetrahedron\nelement vertex 4\nproperty double x\nproperty double y\n"
         "property double z\nproperty double nx\nproperty double ny\nproperty double nz\nproperty uchar label\n"
         "element face 4\nproperty list uchar int vertex_indices\nend_header\n")
    body = "".join(f"{x} {y} {z} 0 0 1 {i}\n" for i, (x, y, z) in enumerate(TETRA_V))
    body += "".join(f"3 {a} {b} {c}\n" for a, b, c in TETRA_F)
    write("ply", "tetra_ascii.ply", h + body)
    # Binary little endian, doubles, as the frdac writer emits.
    h = ("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
         "property double z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n").encode()
    b = b"".join(struct.pack("<3d", *v) for v in TETRA_V)
    b += b"".join(struct.pack("<B3i", 3, *f) for f in TETRA_F)
    write("ply", "tetra_binary_le.ply", h + b)
    # Binary big endian, floats, uint indices, the 'vertex_index' spelling, CRLF header.
    h = ("ply\r\nformat binary_big_endian 1.0\r\nobj_info generated\r\nelement vertex 4\r\nproperty float x\r\n"
         "property float y\r\nproperty float z\r\nelement face 4\r\nproperty list uchar uint vertex_index\r\n"
         "end_header\r\n").encode()
    b = b"".join(struct.pack(">3f", *v) for v in TETRA_V)
    b += b"".join(struct.pack(">B3I", 3, *f) for f in TETRA_F)
    write("ply", "tetra_binary_be.ply", h + b)
    # ASCII quads (fan triangulation), colours, an extra element after the faces.
    h = ("ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 2\n"
         "property list uchar int vertex_indices\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
         "end_header\n")
    body = "0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 9 9 9\n0.5 0.5 1e-3 1 2 3\n"
    body += "4 0 1 2 3\n3 0 1 4\n0 1\n"
    write("ply", "quad_ascii.ply", h + body)
    # Clouds: vertex element only (normal_x spelling), and binary with an int16/uint64 mix.
    h = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
         "property float normal_x\nproperty float normal_y\nproperty float normal_z\nend_header\n")
    write("ply", "cloud_ascii.ply", h + "0 0 0 0 0 1\n+1.5 -2e-3 .25 0 1 0\n-0 1E2 3 1 0 0\n")
    h = ("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty short x\nproperty ushort y\n"
         "property int8 z\nproperty uint64 intensity\nend_header\n").encode()
    b = struct.pack("<hHbQ", -3, 7, -1, 2**40) + struct.pack("<hHbQ", 5, 0, 127, 1)
    write("ply", "cloud_binary_ints.ply", h + b)
    # A list-valued vertex property and an empty face list (count 0).
    h = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty list uchar float extra\n"
         "property float x\nproperty float y\nproperty float z\nelement face 1\n"
         "property list ushort int vertex_indices\nend_header\n").encode()
    b = b"".join(struct.pack("<Bf3f", 1, 9.0, *v) for v in TETRA_V[:3])
    b += struct.pack("<H3i", 3, 0, 1, 2)
    write("ply", "list_vertex_prop.ply", h + b)


def stl():
    def facet(a, b, c):
        s = " facet normal 0 0 0\n  outer loop\n"
        for v in (a, b, c):
            s += "   vertex {} {} {}\n".format(*TETRA_V[v])
        return s + "  endloop\n endfacet\n"
    write("stl", "tetra_ascii.stl", "solid tetra\n" + "".join(facet(*f) for f in TETRA_F) + "endsolid tetra\n")
    up = "SOLID UPPER\r\n" + "".join(facet(*f).upper().replace("\n", "\r\n") for f in TETRA_F[:2]) + "ENDSOLID\r\n"
    write("stl", "upper_crlf_ascii.stl", up)

    def binary(header):
        b = header.ljust(80, b" ")[:80] + struct.pack("<I", len(TETRA_F))
        for f in TETRA_F:
            b += struct.pack("<3f", 0, 0, 0)
            for v in f:
                b += struct.pack("<3f", *TETRA_V[v])
            b += struct.pack("<H", 0)
        return b
    write("stl", "tetra_binary.stl", binary(b"binary tetrahedron"))
    write("stl", "binary_solid_header.stl", binary(b"solid but binary"))
    # -0 and +0 weld to one vertex.
    b = b"\0" * 80 + struct.pack("<I", 1) + struct.pack("<3f", 0, 0, 1)
    b += struct.pack("<3f", -0.0, 0, 0) + struct.pack("<3f", 1, 0, 0) + struct.pack("<3f", 0.0, 0, 0)
    write("stl", "signed_zero_binary.stl", b + struct.pack("<H", 0))


def obj():
    s = "# tetrahedron with per-vertex normals\n"
    s += "".join("v {} {} {}\n".format(*v) for v in TETRA_V)
    s += "vn 0 0 -1\nvn 0 -1 0\nvn -1 0 0\nvn 1 1 1\n"
    s += "".join("f {0}//{0} {1}//{1} {2}//{2}\n".format(a + 1, b + 1, c + 1) for a, b, c in TETRA_F)
    write("obj", "tetra_normals.obj", s)
    s = ("mtllib none.mtl\no cube_face\ng group\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
         "usemtl m\ns off\nf 1/1 2/2 3/3 4/4\nl 1 2\np 3\n")
    write("obj", "quad_texture.obj", s)
    s = ("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvn 0 0 1\r\nvt 0.5 0.5\r\nf -3/-1/-1 -2/1/1 -1/-1/1\r\n"
         "v 0 0 1\nf 1 2 4\n")
    write("obj", "negative_full_corners.obj", s)


def pcd():
    hdr = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n")
    write("pcd", "xyz_ascii.pcd", hdr + "0 0 0\n1 2 3\n-1.5e-3 4 +5\n")
    hdr = ("VERSION .7\nFIELDS x y z normal_x normal_y normal_z curvature\nSIZE 8 8 8 4 4 4 4\nTYPE F F F F F F F\n"
           "COUNT 1 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n")
    write("pcd", "normals_ascii.pcd", hdr + "0 0 0 0 0 1 0.1\n1 1 1 1 0 0 0\n")
    hdr = ("VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"
           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary\n").encode()
    write("pcd", "xyz_rgb_binary.pcd", hdr + struct.pack("<3fI", 0, 0, 0, 0xff0000) + struct.pack("<3fI", 1, 2, 3, 7))
    hdr = ("VERSION 0.7\nFIELDS x y z histogram\nSIZE 8 8 8 2\nTYPE F F F I\nCOUNT 1 1 1 3\nWIDTH 2\nHEIGHT 2\n"
           "DATA binary\n").encode()
    body = b"".join(struct.pack("<3d3h", i, i * 0.5, -i, 1, 2, 3) for i in range(4))
    write("pcd", "organized_f8_binary.pcd", hdr + body)
    hdr = "fields x y z\nsize 4 4 4\ntype F F F\nwidth 1\npoints 1\ndata ascii\n"
    write("pcd", "lowercase_no_count.pcd", hdr + "1 2 3\n")


def study_config():
    for name in ("study.yaml", "study-paper-loop.yaml"):
        shutil.copyfile(os.path.join(ROOT, "config", name), os.path.join(CORPUS, "study_config", name))
    write("study_config", "empty.yaml", "")
    write("study_config", "small.yaml",
          "seed: 7\nruns_per_level: 2\nmethods: [ryden]\nscenarios:\n  dynamic-fast: {runs: 2, seeds: [1, 2]}\n"
          "  mine: {base: static, d_safe_ours_m: 0.012, reference: ref2}\n"
          "ryden: {theta_deg: 2, cloud_points: 500}\ncontroller: {compliance: [1, 2, 3]}\n")
    write("study_config", "sections.yaml",
          "phantom:\n  source: \"meshes/aorta.ply\"\n  unit: mm\ndeformation:\n  profile: pump\n"
          "  fast: {magnitude_m: 0.004, frequency_hz: 2}\n  mixed_switch: time\nsurgeon:\n"
          "  constrained_step: compliance-clipped\nloop:\n  paper_faithful_single_loop: true\n"
          "  single_loop_periods_from: 'results/summary.json'\ncamera: {hfov_deg: 70}\n")


def pointcloud2():
    def msg(height, width, point_step, row_step, flags, fields, data, sec=1, nsec=5):
        b = struct.pack("<4IB2IB", height, width, point_step, row_step, flags, sec, nsec, len(fields))
        for name, offset, datatype, count in fields:
            b += struct.pack("<B", len(name)) + name.encode() + struct.pack("<IBI", offset, datatype, count)
        return b + data
    xyz = [("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1)]
    pts = [(0, 0, 0.5), (1, 2, 3), (-1, 0.25, 2)]
    data = b"".join(struct.pack("<3f4x", *p) for p in pts)
    write("pointcloud2", "xyz_f32.bin", msg(1, 3, 16, 48, 0b1100, xyz, data))
    data = b"".join(struct.pack(">3f4x", *p) for p in pts)
    write("pointcloud2", "xyz_f32_bigendian.bin", msg(1, 3, 16, 48, 0b0111, xyz, data))
    f64 = [("z", 16, 8, 1), ("rgb", 24, 7, 1), ("x", 0, 8, 1), ("y", 8, 8, 1)]
    data = b""
    for _ in range(2):
        data += b"".join(struct.pack("<3df4x", *p, 0.5) for p in pts[:2]) + b"\xee" * 8  # 8 bytes of row padding
    write("pointcloud2", "organized_f64_padded.bin", msg(2, 2, 32, 72, 0b1000, f64, data))
    nan = struct.pack("<f", float("nan"))
    data = struct.pack("<3f4x", 1, 1, 1) + nan * 3 + b"\0" * 4 + struct.pack("<3f4x", 2, 2, 2)
    write("pointcloud2", "with_nan.bin", msg(1, 3, 16, 48, 0b0100, xyz, data))
    write("pointcloud2", "missing_field.bin", msg(1, 1, 16, 16, 0, xyz[:2], b"\0" * 16))


if __name__ == "__main__":
    os.makedirs(os.path.join(CORPUS, "study_config"), exist_ok=True)
    ply()
    stl()
    obj()
    pcd()
    study_config()
    pointcloud2()
