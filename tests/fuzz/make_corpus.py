#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpus (tests/fuzz/corpus/<target>/): small valid inputs of every
format and variant each reader and parser accepts, so that fuzzing starts from the accepted paths.
Run from anywhere; the files are committed, so only a change of formats needs a rerun."""
import bz2
import gzip
import os
import struct

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
SPLIT = b"\n#bccray-fuzz-data\n"  # fuzz_nrrd.cpp: a detached header, then its data file


def put(target, name, data):
    os.makedirs(os.path.join(root, target), exist_ok=True)
    with open(os.path.join(root, target, name), "wb") as f:
        f.write(data)


def gz(data):
    return gzip.compress(data, mtime=0)


def nrrd(type_, sizes, encoding, extra=b"", data_file=None):
    h = b"NRRD0004\n# bccray fuzz seed\ntype: %s\ndimension: 3\nsizes: %d %d %d\n" % ((type_,) + sizes)
    h += b"encoding: %s\nendian: little\n" % encoding + extra
    if data_file:
        h += b"data file: %s\n" % data_file
    return h + b"\n"


u8 = bytes(range(12))                                      # 3x2x2 uint8
f32 = struct.pack("<16f", *[i * 0.25 - 1 for i in range(16)])  # 2x2x4 float32
bcc_keys = (b"space dimension: 3\nspace directions: (1,0,0) (0,1,0) (0,0,0.5)\nspace origin: (0,0,0)\n"
            b"kinds: space space space\nbccray_lattice:=bcc\n"
            b"bccray_layout:=z-stacked-planes odd-planes-offset-half-xy\n"
            b"bccray_cube_side:=1 1 1\nbccray_origin:=0 0 0\nbccray_box_min:=0 0 0\nbccray_box_max:=1 1 1.5\n")
seeds_nrrd = {
    "cc_raw.nrrd": nrrd(b"uchar", (3, 2, 2), b"raw", b"spacings: 1 1 2\n") + u8,
    "cc_gzip.nrrd": nrrd(b"short", (3, 2, 2), b"gzip", b"space dimension: 3\nspace origin: (1,2,3)\n"
                         b"space directions: (0.5,0,0) (0,0.5,0) (0,0,1)\n") + gz(struct.pack("<12h", *range(-6, 6))),
    "bcc_float.nrrd": nrrd(b"float", (2, 2, 4), b"raw", bcc_keys) + f32,
    "cc_bzip2_skip.nrrd": nrrd(b"ushort", (2, 2, 1), b"bzip2", b"byte skip: 2\n")
    + bz2.compress(b"sk" + struct.pack("<4H", 1, 2, 3, 65535)),
    "cc_ascii.nrrd": nrrd(b"ushort", (2, 2, 1), b"ascii") + b"1 2\n3 65535\n",
    "detached_gzip.nhdr": nrrd(b"uchar", (3, 2, 2), b"gzip", data_file=b"input.data")[:-1] + SPLIT + gz(u8),
    "detached_raw_skip.nhdr": nrrd(b"uchar", (3, 2, 2), b"raw", b"byte skip: 4\n", b"input.data")[:-1] + SPLIT
    + b"skip" + u8,
    # The fields bccray screens before Teem parses them (volume_io.cpp, checkNrrdHeader).
    "cc_quoted.nrrd": nrrd(b"uchar", (3, 2, 2), b"raw", b"space dimension: 3\nlabels: \"x\" \"y \\\"q\\\"\" \"z\"\n"
                           b"units: \"mm\" \"mm\" \"mm\"\nspace units: \"mm\" \"mm\" \"mm\"\n"
                           b"centers: cell cell cell\n") + u8,
    "detached_list_lineskip.nhdr": nrrd(b"uchar", (3, 2, 2), b"raw", b"line skip: 1\n")[:-1]
    + b"data file: LIST 3\ninput.data" + SPLIT + b"a line\n" + u8,
    # Teem once closed this attached file twice (its header check fails after the data file is open).
    "late_header_check.nrrd": nrrd(b"ushort", (2, 2, 1), b"raw", b"block size: 2\n") + struct.pack("<4H", 1, 2, 3, 4),
}
for name, data in seeds_nrrd.items():
    put("fuzz_nrrd", name, data)


def nifti1(datatype, bitpix, dims, data, magic=b"n+1\0", scl=(0.0, 0.0)):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 2, 0, 0, 0, 0)
    struct.pack_into("<fff", h, 108, 352.0 if magic == b"n+1\0" else 0.0, *scl)
    h[344:348] = magic
    return bytes(h) + (b"\0" * 4 + data if magic == b"n+1\0" else data)


def nifti2(datatype, bitpix, dims, data, magic=b"n+2\0\r\n\x1a\n"):
    h = bytearray(540)
    struct.pack_into("<i", h, 0, 540)
    h[4:12] = magic
    struct.pack_into("<hh", h, 12, datatype, bitpix)
    struct.pack_into("<8q", h, 16, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<8d", h, 104, 1, 1, 0.5, 1, 0, 0, 0, 0)
    single = magic.startswith(b"n+2")
    struct.pack_into("<qdd", h, 168, 544 if single else 0, 0.0, 0.0)
    return bytes(h) + (b"\0" * 4 + data if single else data)


seeds_nifti = {
    "n1_uint8.nii": nifti1(2, 8, (3, 2, 2), u8),
    "n1_int16_scaled.nii": nifti1(4, 16, (3, 2, 2), struct.pack("<12h", *range(12)), scl=(0.5, 1.0)),
    "n1_pair.hdrimg": nifti1(16, 32, (2, 2, 4), f32, magic=b"ni1\0"),
    "n2_uint16.nii": nifti2(512, 16, (3, 2, 2), struct.pack("<12H", *range(12))),
    "n2_pair.hdrimg": nifti2(2, 8, (3, 2, 2), u8, magic=b"ni2\0\r\n\x1a\n"),
}
seeds_nifti["n1_gzip.nii.gz"] = gz(seeds_nifti["n1_uint8.nii"])
for name, data in seeds_nifti.items():
    put("fuzz_nifti", name, data)

# fuzz_volume.cpp: the first byte picks the file name (0 .nrrd, 3 .nii, 4 .nii.gz, 2 .nhdr).
put("fuzz_volume", "nrrd", b"\0" + seeds_nrrd["cc_raw.nrrd"])
put("fuzz_volume", "nrrd_bcc", b"\0" + seeds_nrrd["bcc_float.nrrd"])
put("fuzz_volume", "nii", b"\3" + seeds_nifti["n2_uint16.nii"])
put("fuzz_volume", "nii_gz", b"\4" + seeds_nifti["n1_gzip.nii.gz"])

# fuzz_raw.cpp: type/endian, dims x y z, header bytes, spacing indices; then the samples.
put("fuzz_raw", "uint8", bytes([0, 2, 2, 2, 8, 0, 1, 2]) + bytes(range(8)))
put("fuzz_raw", "int16_big", bytes([0x82, 2, 2, 1, 8, 0, 0, 0]) + struct.pack(">4h", -2, -1, 0, 1))
put("fuzz_raw", "float32", bytes([3, 1, 2, 1, 8, 1, 1, 1]) + struct.pack("<2f", 0.5, -1.5))
put("fuzz_raw", "uint16_header", bytes([1, 2, 1, 1, 12, 0, 0, 0]) + b"hdr!" + struct.pack("<2H", 1, 65535))

put("fuzz_tf", "ramp.json", b"[[0, 0, 0, 0, 0], [0.5, 1, 0.5, 0.25, 0.5], [1, 1, 1, 1, 1]]")
put("fuzz_tf", "step.json", b"[[-1e3, 0, 0, 0, 0], [10, 0, 0, 0, 0], [10, 1, 0, 0, 1]]\n")
put("fuzz_tf", "one.json", b"[[0.5, 0.2, 0.4, 0.6, 0.8]]")

put("fuzz_scene", "orbit.json", b"""{
  "volume": { "file": "ch2.nii.gz", "filter": "bspline3", "non_finite": "zero" },
  "grid": "bcc", "interp": "sheared",
  "camera": { "azimuth": 180, "elevation": 10, "distance": 2.6, "fov": 30 },
  "transfer_function": [[0, 0, 0, 0, 0], [40, 0.95, 0.72, 0.6, 0.015], [255, 1, 1, 1, 0.9]],
  "shading": { "model": "phong", "ambient": 0.3, "diffuse": 0.65, "specular": 0.25, "shininess": 24 },
  "classification": "post", "mode": "iso", "iso": 60, "iso_color": [0.85, 0.82, 0.75],
  "step": 0.5, "size": [64, 48], "background": [0, 0, 0], "ert": 0.99, "jitter": 1
}
""")
put("fuzz_scene", "lookat_raw.json", b"""{
  "volume": { "file": "/data/v.raw", "raw": { "dims": [4, 4, 2], "type": "uint16", "endian": "big",
              "spacing": [1, 1, 2] } },
  "camera": { "eye": [3, 2, 1], "center": [0, 0, 0], "up": [0, 0, 1] },
  "transfer_function": "tf.json", "adaptive": 0.1, "adaptive_depth": 2, "jitter": null,
  "shear": { "axis": "z", "sign": "+-" }, "mode": "dvr", "classification": "pre"
}
""")
put("fuzz_scene", "synth.json", b'{ "volume": { "synth": "ml", "res": 16 }, "grid": "cc", "interp": "trilinear", "mode": "mip" }')
put("fuzz_scene", "clip.json", b'{"clip": {"box": [-0.5, -1, -1, 1, 0.4, 1], "planes": [[-1, 0, 0.3, 0.5], [0, 0, 1, 0.2]]}, "size": [8, 8]}\n')

put("fuzz_points", "points.txt", b"0 0 0\n1.5 -2 3e-3\n\t-1e30 0.25   1\r\n\n")
put("fuzz_points", "one.txt", b"0.1 0.2 0.3")
