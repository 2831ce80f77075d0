#!/usr/bin/env python3
"""Writes the text seeds of the config and sequence harnesses into fuzz/corpus (run by hand after a
change to the formats): the shipped config files behind their reader's selector byte, and for
each sequence format a small folder's files joined by NUL bytes behind the format's byte
(fuzz_sequence.cpp's order). Usage: make_text_seeds.py REPO RENDERED_SEQUENCE_DIR"""
import os
import sys

repo, seq = sys.argv[1], sys.argv[2]
out = os.path.join(repo, "fuzz", "corpus")


def put(harness, name, data):
    with open(os.path.join(out, harness, name), "wb") as f:
        f.write(data)


for sel, names in ((0, ["estimator_120hz.yaml", "estimator_30hz.yaml"]), (1, ["depth.yaml", "depth_30hz_direct.yaml"]),
                   (2, ["egomotion_dds.yaml"])):
    for n in names:
        with open(os.path.join(repo, "config", n), "rb") as f:
            put("config", n, bytes([sel]) + f.read())

render = [open(os.path.join(seq, n), "rb").read() for n in ("sequence.json", "frames.csv")]
tum = [b"# timestamp filename\n1305031102.175304 rgb/1305031102.175304.png\n1305031102.211214 rgb/1305031102.211214.png\n",
       b"# timestamp tx ty tz qx qy qz qw\n1305031102.1758 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
       b"1305031102.2112 1.3410 0.6270 1.6580 0.6574 0.6126 -0.2949 -0.3248\n",
       b"# timestamp filename\n1305031102.160407 depth/1305031102.160407.png\n",
       b"525.0 525.0 319.5 239.5\n"]
kitti = [b"P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n", b"0.000000e+00\n1.036e-01\n",
         b"1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0.8\n"]
euroc = [b"%YAML:1.0\nsensor_type: camera\nrate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
         b"intrinsics: [458.654, 457.296, 367.215, 248.375]\ndistortion_model: radial-tangential\n"
         b"distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n"
         b"T_BS:\n  cols: 4\n  rows: 4\n  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
         b"         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
         b"        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
         b"         0.0, 0.0, 0.0, 1.0]\n",
         b"#timestamp [ns],filename\n1403636579763555584,1403636579763555584.png\n1403636579813555456,1403636579813555456.png\n",
         b"#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
         b"1403636579758555392,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152\n"
         b"1403636579813555456,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863\n"]
seven = [b"585 0 320\n0 585 240\n0 0 1\n",
         b"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", b"1 0 0 0.01\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"]
for sel, name, files in ((0, "render", render), (1, "tum", tum), (2, "kitti", kitti), (3, "euroc", euroc),
                         (4, "7scenes", seven)):
    put("sequence", name, bytes([sel]) + b"\0".join(files))
print("make_text_seeds: config and sequence seeds in %s" % out)
