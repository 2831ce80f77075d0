#!/usr/bin/env python3
"""rostest: bad camera input is dropped with a diagnostics status, nothing crashes, nothing
already estimated is lost, and the next good frame is processed. Also: a stamp that goes back
in time restarts the estimator instead of producing a velocity, and ~reset restarts the pose;
an interval far under the frame period is merged with the next, and a gap of many periods
restarts the estimator (the time rules of the per-frame pipeline)."""
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from dynamic_reconfigure.msg import Config, DoubleParameter, StrParameter
from dynamic_reconfigure.srv import Reconfigure
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Empty

W, H = 160, 120


def texture(shift):
    """A smooth random texture moved sideways by `shift` pixels (sub-pixel, by interpolation)."""
    rng = np.random.RandomState(7)
    base = rng.rand(H // 8 + 2, W // 8 + 40)
    ys = np.arange(H) / 8.0
    xs = (np.arange(W) + shift) / 8.0
    y0, x0 = ys.astype(int), xs.astype(int)
    fy, fx = (ys - y0)[:, None], (xs - x0)[None, :]
    img = ((1 - fy) * ((1 - fx) * base[y0][:, x0] + fx * base[y0][:, x0 + 1]) +
           fy * ((1 - fx) * base[y0 + 1][:, x0] + fx * base[y0 + 1][:, x0 + 1]))
    return (40 + 170 * img).astype(np.uint8)


class BadInput(unittest.TestCase):
    def setUp(self):
        self.img_pub = rospy.Publisher("/camera/image_raw", Image, queue_size=50)
        self.info_pub = rospy.Publisher("/camera/camera_info", CameraInfo, queue_size=50)
        self.odom = []
        self.diag = {}
        rospy.Subscriber("/egomotion/odom", Odometry, self.odom.append, queue_size=200)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=50)
        deadline = time.time() + 30
        while time.time() < deadline and (self.img_pub.get_num_connections() == 0 or
                                          self.info_pub.get_num_connections() == 0):
            time.sleep(0.1)
        self.assertGreater(self.img_pub.get_num_connections(), 0)
        self.frame = 0

    def on_diag(self, msg):
        for s in msg.status:
            self.diag[s.name] = (s.level, {kv.key: kv.value for kv in s.values})

    def send(self, stamp, encoding="mono8", data=None, step=None, info_width=W, shift=None, bigendian=False):
        shift = self.frame * 0.5 if shift is None else shift
        img = Image()
        img.header.stamp = rospy.Time.from_sec(stamp)
        img.is_bigendian = 1 if bigendian else 0
        img.header.frame_id = "camera_optical_frame"
        img.width, img.height, img.encoding = W, H, encoding
        img.step = W if step is None else step
        img.data = texture(shift).tobytes() if data is None else data
        info = CameraInfo()
        info.header = img.header
        info.width, info.height = info_width, H
        info.K = [100.0, 0, 79.5, 0, 100.0, 59.5, 0, 0, 1]
        self.info_pub.publish(info)
        self.img_pub.publish(img)
        self.frame += 1
        time.sleep(0.05)

    def wait_status(self, suffix, at_least):
        """Diagnostics come on a timer: waits (5 s at most) until the status whose name ends with
        `suffix` counts at least `at_least[key]` for each key; returns its (level, values)."""
        deadline = time.time() + 5
        found = (None, {})
        while time.time() < deadline:
            hits = [v for k, v in self.diag.items() if k.endswith(suffix)]
            found = hits[0] if hits else (None, {})
            if hits and all(int(found[1].get(k, "0")) >= n for k, n in at_least.items()):
                break
            time.sleep(0.2)
        return found

    def start_over(self, stamp, **frame):
        """Sends one frame at `stamp`, far from the other tests' stamps: the chain starts again on
        it. Returns the number of odometry messages so far."""
        self.send(stamp, **frame)
        time.sleep(0.3)
        return len(self.odom)

    def wait_odom(self, n):
        deadline = time.time() + 10
        while time.time() < deadline and len(self.odom) < n:
            time.sleep(0.05)

    def test_bad_frames_are_dropped_and_good_ones_go_on(self):
        t = 100.0
        for _ in range(4):
            t += 0.01
            self.send(t)
        self.wait_odom(3)
        self.assertEqual(len(self.odom), 3)
        # Bad frames: unknown encoding, truncated data, too small a step, camera_info mismatch.
        t += 0.01
        self.send(t, encoding="yuv422")
        t += 0.01
        self.send(t, data=texture(0).tobytes()[: W * H // 2])
        t += 0.01
        self.send(t, step=W // 2)
        t += 0.01
        self.send(t, info_width=W + 2)
        time.sleep(0.5)
        self.assertEqual(len(self.odom), 3)  # nothing published for them
        for _ in range(3):
            t += 0.01
            self.send(t)
        self.wait_odom(5)
        # The first good frame after the bad ones is paired with the last good one before them.
        self.assertEqual(len(self.odom), 6)
        for m in self.odom:
            self.assertTrue(np.all(np.isfinite(m.twist.covariance)))
        # Time goes back (a bag loop): a restart, not a velocity.
        t -= 5.0
        self.send(t)
        time.sleep(0.3)
        self.assertEqual(len(self.odom), 6)
        t += 0.01
        self.send(t)
        self.wait_odom(7)
        self.assertEqual(len(self.odom), 7)
        self.assertLess(abs(self.odom[-1].twist.twist.linear.x), 10.0)
        # ~reset restarts the integration at the identity.
        rospy.wait_for_service("/egomotion/reset", timeout=10)
        rospy.ServiceProxy("/egomotion/reset", Empty)()
        t += 0.01
        self.send(t)
        t += 0.01
        self.send(t)
        self.wait_odom(8)
        p = self.odom[-1].pose.pose.position
        self.assertLess(abs(p.x) + abs(p.y) + abs(p.z), 0.5)
        # Diagnostics name the reasons.
        # Each class under its own key.
        classes = ["dropped: invalid input: " + k for k in ("unsupported encoding", "truncated data",
                                                            "step too small", "camera_info size mismatch")]
        level, values = self.wait_status("gradients: frames", {k: 1 for k in classes})
        for k in classes:
            self.assertEqual(int(values.get(k, "0")), 1, k)
        self.assertEqual(level, 1)  # WARN
        ego = self.wait_status("egomotion: estimator", {"restarts: time went back": 1})[1]
        self.assertGreaterEqual(int(ego["restarts: time went back"]), 1)
        # WARN only while frames were dropped recently: the status clears 10 s after the last bad
        # frame (it stayed WARN for good before), and keeps the totals as values.
        deadline = time.time() + 20
        while time.time() < deadline and self.diag.get("gradients: frames", (None,))[0] != 0:
            time.sleep(0.2)
        level, values = self.diag["gradients: frames"]
        self.assertEqual(level, 0)
        for k in classes:
            self.assertEqual(int(values[k]), 1, k)
        self.assertEqual(int(values["dropped in the last 10 s"]), 0)

    def test_big_endian_mono16_is_read_and_the_rate_statuses_are_told_apart(self):
        t = 600.0
        n0 = self.start_over(t)
        for _ in range(3):
            t += 0.01
            # The texture at 16 bits, most significant byte first.
            grey = texture(self.frame * 0.5).astype(np.uint16) * 257 + 3
            self.send(t, encoding="mono16", data=grey.astype(">u2").tobytes(), step=2 * W, bigendian=True)
        self.wait_odom(n0 + 3)
        self.assertEqual(len(self.odom), n0 + 3)
        # Estimated, not dropped (big-endian mono16 was refused); test_gradients checks the bytes.
        for m in self.odom[n0:]:
            v = m.twist.twist
            self.assertLess(abs(v.linear.x) + abs(v.linear.y) + abs(v.linear.z), 10.0)
        # Each nodelet's statuses carry its name (they shared "input rate" in one manager).
        for stage in ("gradients", "egomotion"):
            for which in ("input rate", "output rate"):
                name = "%s: %s" % (stage, which)
                self.assertTrue(self.wait_status(name, {})[0] is not None, name + " not published")

    def test_reconfigure_applies_good_values_and_refuses_bad_ones(self):
        rospy.wait_for_service("/egomotion/set_parameters", timeout=10)
        set_parameters = rospy.ServiceProxy("/egomotion/set_parameters", Reconfigure)

        def request(name=None, value=None):
            c = Config()  # empty: a query
            if isinstance(value, str):
                c.strs.append(StrParameter(name, value))
            elif name is not None:
                c.doubles.append(DoubleParameter(name, value))
            r = set_parameters(c).config  # what is in force after the request
            return dict([(p.name, p.value) for p in r.doubles] + [(p.name, p.value) for p in r.strs])

        t = 200.0
        n0 = self.start_over(t)
        initial = request()
        before = request("sigma_intensity", 0.03)
        self.assertAlmostEqual(before["sigma_intensity"], 0.03)
        # Out of range or unknown to the loss: refused by name, not clamped; nothing changes.
        self.assertAlmostEqual(request("loss_scale", -1.0)["loss_scale"], before["loss_scale"])
        self.assertAlmostEqual(request("min_textured_fraction", 1.5)["min_textured_fraction"],
                               before["min_textured_fraction"])
        self.assertEqual(request("loss", "huber")["loss"], before["loss"])
        # Not reconfigurable (the schedule sizes the pyramids): refused, not ignored silently.
        self.assertEqual(request("schedule", "2:3")["loss"], before["loss"])
        self.assertEqual(request("loss", "tukey")["loss"], "tukey")
        self.assertAlmostEqual(rospy.get_param("/egomotion/sigma_intensity"), 0.03)
        # The chain goes on: the frame before the reconfiguration is still the previous one.
        for _ in range(3):
            t += 0.01
            self.send(t)
        self.wait_odom(n0 + 3)
        self.assertEqual(len(self.odom), n0 + 3)
        for m in self.odom[n0:]:
            self.assertTrue(np.all(np.isfinite(m.twist.covariance)))
        request("sigma_intensity", initial["sigma_intensity"])
        request("loss", initial["loss"])
        ego = self.wait_status("egomotion: estimator", {"reconfigure requests refused": 4})[1]
        self.assertGreaterEqual(int(ego["reconfigure requests refused"]), 4)

    def test_repeated_frames_are_skipped_and_the_next_spans_the_merged_interval(self):
        # A camera that repeats a frame: the copy carries a new stamp but the old image. The
        # texture moves 0.5 px per frame; after the copy the true motion continues.
        t, shift = 300.0, 0.0
        n0 = self.start_over(t, shift=shift)
        for k in range(8):
            t += 0.01
            shift += 0.5
            if k == 4:
                self.send(t, shift=shift - 0.5)  # the repeated frame
            else:
                self.send(t, shift=shift)
        self.wait_odom(n0 + 7)
        time.sleep(0.3)
        twists = self.odom[n0:]
        self.assertEqual(len(twists), 7)  # eight frames, one skipped
        speeds = []
        for m in twists:
            v, w = m.twist.twist.linear, m.twist.twist.angular
            speeds.append(np.sqrt(v.x ** 2 + v.y ** 2 + v.z ** 2 + w.x ** 2 + w.y ** 2 + w.z ** 2))
        # No zero-velocity spike for the copy and no doubled one after it: the pair after the copy
        # spans two intervals and two steps of motion.
        med = float(np.median(speeds))
        self.assertGreater(med, 0.0)
        for s in speeds:
            self.assertGreater(s, 0.6 * med, speeds)
            self.assertLess(s, 1.4 * med, speeds)
        ego = self.wait_status("egomotion: estimator", {"duplicate frames (skipped)": 1})[1]
        self.assertEqual(int(ego["duplicate frames (skipped)"]), 1)

    def test_time_rules_merge_a_tiny_interval_and_restart_after_a_gap(self):
        t = 500.0
        n0 = self.start_over(t)
        for _ in range(4):
            t += 0.01
            self.send(t)
        self.wait_odom(n0 + 4)
        self.assertEqual(len(self.odom), n0 + 4)
        # A frame 1 us after the previous one: merged with the next, not a twist over 1 us.
        self.send(t + 1e-6)
        time.sleep(0.3)
        self.assertEqual(len(self.odom), n0 + 4)
        t += 0.01
        self.send(t)
        self.wait_odom(n0 + 5)
        self.assertEqual(len(self.odom), n0 + 5)
        # 0.5 px per frame at f = 100 px: a few m/s at most, never thousands.
        v = self.odom[-1].twist.twist
        self.assertLess(abs(v.linear.x) + abs(v.linear.y) + abs(v.linear.z), 10.0)
        # 10 s without frames: a restart, not one frame's motion divided by 10 s.
        t += 10.0
        self.send(t)
        time.sleep(0.3)
        self.assertEqual(len(self.odom), n0 + 5)
        t += 0.01
        self.send(t)
        self.wait_odom(n0 + 6)
        self.assertEqual(len(self.odom), n0 + 6)
        ego = self.wait_status("egomotion: estimator", {"merged intervals (under merge_factor)": 1,
                                             "restarts: gap over restart_factor": 1})[1]
        self.assertGreaterEqual(int(ego["merged intervals (under merge_factor)"]), 1)
        self.assertGreaterEqual(int(ego["restarts: gap over restart_factor"]), 1)


if __name__ == "__main__":
    rospy.init_node("test_bad_input")
    rostest.rosrun("hfr_egomotion", "bad_input", BadInput)
