#!/usr/bin/env python3
"""rostest: the full chain with the depth stages (gradients -> egomotion -> translational flow ->
depth, one manager, launch/egomotion.launch depth:=true, the shipped config/depth.yaml; with
depth_measurement:=direct, config/depth_direct.yaml) on a
rendered 512x512 120 Hz corridor bag, on the package's own estimates (the analytic ground-plane
basis of config/pioneer.yaml). The published depth images are checked against the bag's
rendered depth (stamps, frame ids, encoding, NaN only where unknown, accuracy after the first
second), the cloud against the depth image it was made from, depth/camera_info against the
level's intrinsics, and both stages report in the diagnostics."""
import math
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
import sensor_msgs.point_cloud2 as pc2

FRAMES = 181  # 1.5 s at 120 Hz
CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "config")


def min_maps(config):
    """The fewest depth maps the bag must give with a shipped depth file: one per update after
    the first estimate, an update every 120 / max_update_rate frames where the file bounds the
    rate, else every reference_gap frames (the corridor's flow reaches target_parallax_px sooner
    than either)."""
    with open(os.path.join(CONFIG, config)) as f:
        text = f.read()
    def value(key):
        return float(re.search(r"^%s:\s*([0-9.]+)" % key, text, re.M).group(1))
    rate = value("max_update_rate")
    frames = int(round(120 / rate)) if rate > 0 else int(value("reference_gap"))
    return (FRAMES - 2) // frames - 1


def as_array(m, dtype, channels=1):
    a = np.frombuffer(m.data, dtype=dtype)
    return a.reshape(m.height, m.width, channels) if channels > 1 else a.reshape(m.height, m.width)


class DepthChain(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="hfr_depth_chain_")
        cls.bag = cls.tmp + "/corridor.bag"
        subprocess.run(["rosrun", "hfr_egomotion", "render_sequence", "--out", cls.tmp + "/seq", "--frames",
                        str(FRAMES), "--seed", "7", "--bag", cls.bag], check=True, timeout=300,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        cls.truth = {}
        with rosbag.Bag(cls.bag) as b:
            for _, m, _ in b.read_messages(topics=["/camera/depth/image"]):
                cls.truth[m.header.stamp] = as_array(m, np.float32).copy()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def run_chain(self, extra):
        """The bag through egomotion.launch depth:=true (plus `extra`); what the test's
        subscribers received."""
        got = {k: [] for k in ("image", "depth", "var", "info", "points", "flow", "diag", "gt", "odom")}
        subs = [rospy.Subscriber(t, c, lambda m, k=k: got[k].append(m), queue_size=500) for t, c, k in (
            ("/camera/image_raw", Image, "image"), ("/depth/image", Image, "depth"),
            ("/depth/variance", Image, "var"), ("/depth/camera_info", CameraInfo, "info"),
            ("/depth/points", PointCloud2, "points"), ("/flow/translational", Image, "flow"),
            ("/diagnostics", DiagnosticArray, "diag"),
            # rosbag play waits for a subscriber of each of the bag's topics
            ("/camera/depth/image", Image, "gt"), ("/ground_truth/odom", Odometry, "odom"))]
        here = os.path.dirname(__file__)
        chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch", "depth:=true",
                                  "config:=" + os.path.join(here, "..", "config", "pioneer.yaml")] + extra,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            deadline = time.time() + 60
            outputs = [s for s in subs if s.name.startswith("/depth/")]
            while time.time() < deadline and not all(s.get_num_connections() > 0 for s in outputs):
                time.sleep(0.2)
            time.sleep(2.0)
            subprocess.run(["rosbag", "play", "-q", "-r", "0.25", "--wait-for-subscribers", "-d", "1", self.bag],
                           check=True, timeout=400, stdin=subprocess.DEVNULL)
            time.sleep(2.0)
        finally:
            os.killpg(chain.pid, signal.SIGINT)
            try:
                chain.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(chain.pid, signal.SIGKILL)
            for s in subs:
                s.unregister()
        return got

    def test_standalone_nodes(self):
        # standalone:=true runs the same classes as four nodes (no manager): the depth stages
        # publish the same topics, one map per update, with the image's frame.
        got = self.run_chain(["standalone:=true"])
        self.assertEqual(len(got["image"]), FRAMES)
        self.assertGreaterEqual(len(got["depth"]), min_maps("depth.yaml"))
        stamps = set(m.header.stamp for m in got["image"])
        for m in got["depth"]:
            self.assertIn(m.header.stamp, stamps)
            self.assertEqual((m.encoding, m.header.frame_id), ("32FC1", got["image"][0].header.frame_id))
        self.assertTrue(np.isfinite(as_array(got["depth"][-1], np.float32)).any())

    def test_direct_measurement(self):
        # depth_measurement:=direct: DepthMapNodelet alone, from the gradients and the egomotion's
        # camera motion (no translational flow published); the same outputs.
        got = self.run_chain(["depth_measurement:=direct"])
        self.assertEqual(len(got["image"]), FRAMES)
        self.assertEqual(got["flow"], [])
        self.assertGreaterEqual(len(got["depth"]), min_maps("depth_direct.yaml"))
        stamps = [m.header.stamp for m in got["image"]]
        err, err_aligned, frac, maps = self.accuracy(got, stamps)
        print("[ measured ] direct: median relative error %.4f (scale-aligned %.4f), confident fraction %.3f over %d "
              "maps" % (err, err_aligned, frac, maps))
        # Measured 0.193 (the same basis's estimates as the flow's 0.171 below; no rotation
        # correction here, there is no dense flow), 0.711 confident; held, not a goal.
        self.assertLess(err, 0.25)
        self.assertLess(err_aligned, 0.25)
        self.assertGreater(frac, 0.5)
        self.assertTrue(got["points"])
        names = {st.name for d in got["diag"] for st in d.status}
        self.assertIn("depth: map", names)

    def accuracy(self, got, stamps):
        """Median over the maps after the first second of the median relative error against the
        rendered depth (2x2 blocks of one surface), of the same after a median scale alignment,
        and of the confident fraction of the valid pixels."""
        errors, aligned, fractions = [], [], []
        for m in got["depth"]:
            if (m.header.stamp - stamps[0]).to_sec() < 1.0:
                continue
            gt = self.truth[m.header.stamp].reshape(256, 2, 256, 2)
            lo, hi = gt.min(axis=(1, 3)), gt.max(axis=(1, 3))
            valid = (lo > 0) & (hi <= 1.05 * lo)
            g = gt.mean(axis=(1, 3))
            z = as_array(m, np.float32)
            ok = valid & np.isfinite(z)
            errors.append(np.median(np.abs(z[ok] - g[ok]) / g[ok]))
            # A monocular map's scale is the basis's translation scale: aligned by the median ratio.
            k = np.median(g[ok] / z[ok])
            aligned.append(np.median(np.abs(k * z[ok] - g[ok]) / g[ok]))
            fractions.append(ok.sum() / valid.sum())
        self.assertTrue(errors)
        return float(np.median(errors)), float(np.median(aligned)), float(np.median(fractions)), len(errors)

    def test_depth_chain_on_a_rendered_bag(self):
        got = self.run_chain([])
        self.assertEqual(len(got["image"]), FRAMES)
        frame_id = got["image"][0].header.frame_id
        stamps = [m.header.stamp for m in got["image"]]
        self.assertGreaterEqual(len(got["depth"]), min_maps("depth.yaml"))
        self.assertEqual([m.header.stamp for m in got["var"]], [m.header.stamp for m in got["depth"]])
        self.assertEqual([m.header.stamp for m in got["flow"]], [m.header.stamp for m in got["depth"]])
        for m in got["depth"]:
            self.assertIn(m.header.stamp, stamps)
            self.assertEqual(m.header.frame_id, frame_id)
            self.assertEqual((m.encoding, m.width, m.height), ("32FC1", 256, 256))
            z = as_array(m, np.float32)
            known = np.isfinite(z)
            self.assertFalse(np.isinf(z).any())
            self.assertTrue(np.all(z[known] > 0.0))  # NaN where unknown, a positive depth elsewhere
        for m in got["flow"]:
            self.assertEqual(m.encoding, "32FC2")
        info = got["info"][-1]
        self.assertEqual((info.width, info.height, info.header.frame_id), (256, 256, frame_id))
        self.assertAlmostEqual(info.K[0], 128.0, delta=1e-6)  # 90 degrees over 256 px
        # Accuracy after the first second, against the rendered depth.
        err, err_aligned, frac, maps = self.accuracy(got, stamps)
        print("[ measured ] depth chain: median relative error %.4f (scale-aligned %.4f), confident fraction %.3f "
              "over %d maps" % (err, err_aligned, frac, maps))
        # Measured 0.171 (scale-aligned 0.023), 0.957 confident, on the estimates of the analytic
        # ground-plane basis of pioneer.yaml, whose translation's scale is off here (the map's
        # error is that scale: aligned, it is the core test's 0.022, test_depth's
        # CorridorOwnEstimates); before each update corrected the rotation from the flow, 0.153
        # (0.146) and 0.838. The chain's figures are held here, not goals.
        self.assertLess(err, 0.20)
        self.assertLess(err_aligned, 0.05)
        self.assertGreater(frac, 0.9)
        # The cloud: the confident pixels of a depth image of the same stamp, finite, in the
        # camera's optical frame.
        self.assertTrue(got["points"])
        # PCL's header keeps microseconds: the cloud's stamp is the depth image's to within 1 us.
        depth_by_us = {m.header.stamp.to_nsec() // 1000: m for m in got["depth"]}
        for c in got["points"][-3:]:
            self.assertEqual(c.header.frame_id, frame_id)
            self.assertEqual(c.header.stamp.to_nsec() % 1000, 0)
            self.assertIn(c.header.stamp.to_nsec() // 1000, depth_by_us)
            pts = np.array(list(pc2.read_points(c, field_names=("x", "y", "z", "intensity"))))
            self.assertTrue(np.all(np.isfinite(pts)))
            z = as_array(depth_by_us[c.header.stamp.to_nsec() // 1000], np.float32)
            self.assertEqual(len(pts), int(np.isfinite(z).sum()))
            self.assertTrue(np.allclose(np.sort(pts[:, 2]), np.sort(z[np.isfinite(z)]), rtol=1e-6))
        names = {st.name for d in got["diag"] for st in d.status}
        self.assertIn("depth: map", names)
        self.assertIn("translational flow: flow", names)
        # The rotation the depth stages corrected: finite, within the two corrections' bounds
        # (max_rotation_correction_deg 1 each in config/depth.yaml).
        turns = [float(kv.value) for d in got["diag"] for st in d.status if st.name == "translational flow: flow"
                 for kv in st.values if kv.key == "rotation correction (deg, last)"]
        self.assertTrue(turns)
        self.assertTrue(all(0.0 <= t <= 2.0 for t in turns), turns)


if __name__ == "__main__":
    rospy.init_node("test_depth_chain")
    rostest.rosrun("hfr_egomotion", "depth_chain", DepthChain)
