#!/usr/bin/env python3
"""rostest: the malformed-input matrix. 18 classes of bad or unusual camera input, 100 of each,
shuffled and each followed by a good frame, into the chain (GradientNodelet + EgomotionNodelet,
a basis file for the 160x120 camera): nothing crashes, no NaN or Inf in any output, each class is
counted under its own diagnostics key (100 each), every good frame after a bad one is
estimated, the accepted variants (big-endian mono16, padded rows) are estimated themselves, and
padded rows give the same twists as the same frames unpadded."""
import collections
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_bad_input import H, W, texture  # noqa: E402 (the same 160x120 texture)

N = 100
DT = 1.0 / 120
# class: (status, key) where it must be counted; None for the accepted variants.
CLASSES = {
    "unsupported encoding": ("gradients: frames", "dropped: invalid input: unsupported encoding"),
    "empty encoding": ("gradients: frames", "dropped: invalid input: empty encoding"),
    "zero size": ("gradients: frames", "dropped: invalid input: empty image"),
    "1x1 image": ("gradients: frames", "dropped: invalid input: image size"),
    "truncated data": ("gradients: frames", "dropped: invalid input: truncated data"),
    "step too small": ("gradients: frames", "dropped: invalid input: step too small"),
    "32-bit step wrap": ("gradients: frames", "dropped: invalid input: size over 4 GiB"),
    "camera_info size mismatch": ("gradients: frames", "dropped: invalid input: camera_info size mismatch"),
    "NaN intrinsics": ("gradients: frames", "dropped: invalid input: non-finite intrinsics"),
    "zero intrinsics": ("gradients: frames", "dropped: invalid input: non-positive focal length"),
    "no camera_info": ("gradients: frames", "dropped: no camera_info"),
    "resolution change": ("egomotion: estimator", "dropped: no basis"),
    "time back": ("egomotion: estimator", "restarts: time went back"),
    "10 s gap": ("egomotion: estimator", "restarts: gap over restart_factor"),
    "1 us interval": ("egomotion: estimator", "merged intervals (under merge_factor)"),
    "repeated frame": ("egomotion: estimator", "duplicate frames (skipped)"),
    "big-endian mono16": None,
    "padded rows": None,
}


def finite(m):
    return all(math.isfinite(x) for x in m)


class MalformedInput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="hfr_matrix_")
        run = ["rosrun", "hfr_egomotion"]
        subprocess.run(run + ["render_sequence", "--out", cls.tmp + "/seq", "--width", str(W), "--height", str(H),
                              "--frames", "2", "--no-depth"], check=True, timeout=120, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        subprocess.run(run + ["make_basis", cls.tmp + "/seq", "--dof", "6dof", "--out", cls.tmp + "/basis.json"],
                       check=True, timeout=120, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        # The rendered camera's intrinsics (90 degrees across W), which the basis is for.
        cls.fx = (W / 2.0) / math.tan(math.radians(45.0))
        cls.chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch",
                                      "basis_file:=" + cls.tmp + "/basis.json"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)

    @classmethod
    def tearDownClass(cls):
        os.killpg(cls.chain.pid, signal.SIGINT)
        try:
            cls.chain.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(cls.chain.pid, signal.SIGKILL)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def setUp(self):
        self.img_pub = rospy.Publisher("/camera/image_raw", Image, queue_size=100)
        self.info_pub = rospy.Publisher("/camera/camera_info", CameraInfo, queue_size=100)
        self.odom, self.twist, self.diag = [], [], {}
        rospy.Subscriber("/egomotion/odom", Odometry, self.odom.append, queue_size=5000)
        rospy.Subscriber("/egomotion/twist_with_covariance", TwistWithCovarianceStamped, self.twist.append,
                         queue_size=5000)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=100)
        deadline = time.time() + 60
        while time.time() < deadline and (self.img_pub.get_num_connections() == 0 or
                                          self.info_pub.get_num_connections() == 0):
            time.sleep(0.1)
        time.sleep(2.0)
        self.shift = 0.0

    def on_diag(self, msg):
        for s in msg.status:
            self.diag[s.name] = {kv.key: kv.value for kv in s.values}

    def frame(self, stamp, kind="good", shift=None):
        """The image and camera_info of one frame of class `kind` (or a good one) at `stamp`."""
        if shift is None:
            self.shift = (self.shift + 0.5) % 120  # within the texture (a jump back every 240 frames)
            shift = self.shift
        pixels = texture(shift)
        img = Image()
        img.header.stamp = rospy.Time.from_sec(stamp)
        img.header.frame_id = "camera_optical_frame"
        img.width, img.height, img.encoding, img.step = W, H, "mono8", W
        img.data = pixels.tobytes()
        info = CameraInfo()
        info.header = img.header
        info.width, info.height = W, H
        info.K = [self.fx, 0, (W - 1) / 2.0, 0, self.fx, (H - 1) / 2.0, 0, 0, 1]
        if kind == "unsupported encoding":
            img.encoding = "yuv422"
        elif kind == "empty encoding":
            img.encoding = ""
        elif kind == "zero size":
            img.width = img.height = img.step = 0
            img.data = b""
            info.width = info.height = 0
        elif kind == "1x1 image":
            img.width = img.height = img.step = 1
            img.data = b"\x80"
            info.width = info.height = 1
        elif kind == "truncated data":
            img.data = img.data[: W * H // 2]
        elif kind == "step too small":
            img.step = W // 2
        elif kind == "32-bit step wrap":
            img.step = 0x80000000  # step x height wraps in 32 bits
        elif kind == "camera_info size mismatch":
            info.width = W + 2
        elif kind == "NaN intrinsics":
            info.K = [float("nan")] + list(info.K[1:])
        elif kind == "zero intrinsics":
            info.K = [0.0] * 9
        elif kind == "resolution change":
            small = pixels[::2, ::2]
            img.width, img.height, img.step = W // 2, H // 2, W // 2
            img.data = np.ascontiguousarray(small).tobytes()
            info.width, info.height = W // 2, H // 2
            info.K = [self.fx / 2, 0, (W / 2 - 1) / 2.0, 0, self.fx / 2, (H / 2 - 1) / 2.0, 0, 0, 1]
        elif kind == "big-endian mono16":
            img.encoding, img.is_bigendian, img.step = "mono16", 1, 2 * W
            img.data = (pixels.astype(np.uint16) * 257).astype(">u2").tobytes()
        elif kind == "padded rows":
            img.step = W + 16
            img.data = np.hstack([pixels, np.full((H, 16), 7, np.uint8)]).tobytes()
        return img, info

    def send(self, img, info, with_info=True):
        if with_info:
            self.info_pub.publish(info)
        self.img_pub.publish(img)
        time.sleep(0.006)

    def not_estimated(self, stamps):
        """The stamps (with their multiplicity: a jump back can repeat one) without an estimate."""
        return list((collections.Counter(stamps) - collections.Counter(m.header.stamp.to_nsec() for m in self.odom))
                    .elements())

    def wait_for(self, stamps, timeout=20):
        deadline = time.time() + timeout
        while time.time() < deadline and self.not_estimated(stamps):
            time.sleep(0.1)

    def test_matrix(self):
        # Padded rows against the same frames unpadded: the same twists, bit for bit. Both runs
        # have the same stamps (the second starts after a jump back to the first's start, which
        # restarts the estimator and the odometry), as the pipeline's stamps are relative to the
        # first frame's: other stamps would change the intervals in the last bits.
        t = 900.0
        runs = []
        for kind in ("good", "padded rows"):
            t0 = len(self.twist)
            for k in range(6):
                self.send(*self.frame(t + k * DT, kind, shift=0.5 * k))
            self.wait_for([rospy.Time.from_sec(t + k * DT).to_nsec() for k in range(1, 6)])
            runs.append([(m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.z)
                         for m in self.twist[t0:]])
        self.assertEqual(len(runs[0]), 5)
        self.assertEqual(runs[0], runs[1])

        t = 2000.0
        plan = [k for k in CLASSES for _ in range(N)]
        random.Random(1).shuffle(plan)
        self.send(*self.frame(t))
        expected, prev_img = [], None
        for kind in plan:
            if kind == "time back":
                t -= 5.0
            elif kind == "10 s gap":
                t += 10.0
            elif kind == "1 us interval":
                t += 1e-6
            else:
                t += DT
            if kind == "repeated frame":
                img, info = self.frame(t, "good", shift=self.shift)  # the previous good frame's pixels
            elif kind in ("time back", "10 s gap", "1 us interval"):
                img, info = self.frame(t)
            else:
                img, info = self.frame(t, kind)
            self.send(img, info, with_info=kind != "no camera_info")
            if CLASSES[kind] is None:
                expected.append(img.header.stamp.to_nsec())  # accepted: estimated itself
            t += DT
            img, info = self.frame(t)
            self.send(img, info)
            expected.append(img.header.stamp.to_nsec())  # the good frame after: estimated
        for _ in range(25):  # images still waiting for a camera_info are given up after 20 more
            t += DT
            img, info = self.frame(t)
            self.send(img, info)
            expected.append(img.header.stamp.to_nsec())
        self.wait_for(expected)
        time.sleep(1.5)  # the diagnostics of the last frames
        missing = self.not_estimated(expected)
        self.assertEqual(missing, [], "%d good or accepted frames without an estimate" % len(missing))
        for m in self.odom + self.twist:
            if isinstance(m, Odometry):
                p, q = m.pose.pose.position, m.pose.pose.orientation
                self.assertTrue(finite([p.x, p.y, p.z, q.x, q.y, q.z, q.w]) and finite(m.pose.covariance))
                v = m.twist
            else:
                v = m.twist
            tw = v.twist
            self.assertTrue(finite([tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y,
                                    tw.angular.z]) and finite(v.covariance))
        for kind, where in CLASSES.items():
            if where is None:
                continue
            status, key = where
            got = int(self.diag.get(status, {}).get(key, "-1"))
            # The padded-row comparison's second run starts after a jump back, and the matrix
            # after a jump forward: one restart of each of its own.
            extra = 1 if key in ("restarts: time went back", "restarts: gap over restart_factor") else 0
            self.assertEqual(got, N + extra, "%s: %s of %s is %d" % (kind, key, status, got))


if __name__ == "__main__":
    rospy.init_node("test_malformed_input")
    rostest.rosrun("hfr_egomotion", "malformed_input", MalformedInput)
