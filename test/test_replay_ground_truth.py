#!/usr/bin/env python3
"""rostest: a bag written by `render_sequence --bag` replays through ROS. Every frame yields one
image, one camera_info and one ground-truth odometry carrying the frame's stamp, in REP 105
frames, and the static camera transform is latched on /tf_static."""
import os
import shutil
import subprocess
import tempfile
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage

FRAMES = 12
FPS = 120.0
STAMP_OFFSET = 1000.0  # BagWriter::kStampOffset


class ReplayGroundTruth(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="hfr_replay_")
        self.bag = os.path.join(self.tmp, "corridor.bag")
        subprocess.run(["rosrun", "hfr_egomotion", "render_sequence", "--out", os.path.join(self.tmp, "seq"),
                        "--frames", str(FRAMES), "--width", "64", "--height", "48", "--bag", self.bag],
                       check=True, timeout=120, stdout=subprocess.DEVNULL)
        self.msgs = {"image": [], "info": [], "depth": [], "odom": [], "tf": []}

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_every_frame_replays_with_its_stamp_and_frames(self):
        subs = [
            rospy.Subscriber("/camera/image_raw", Image, lambda m: self.msgs["image"].append(m), queue_size=100),
            rospy.Subscriber("/camera/camera_info", CameraInfo, lambda m: self.msgs["info"].append(m), queue_size=100),
            rospy.Subscriber("/camera/depth/image", Image, lambda m: self.msgs["depth"].append(m), queue_size=100),
            rospy.Subscriber("/ground_truth/odom", Odometry, lambda m: self.msgs["odom"].append(m), queue_size=100),
            rospy.Subscriber("/tf_static", TFMessage, lambda m: self.msgs["tf"].append(m), queue_size=10),
        ]
        # Half speed, waiting for a subscriber on every topic, so nothing is lost to set-up.
        play = subprocess.run(["rosbag", "play", "-q", "-r", "0.5", "--wait-for-subscribers", self.bag],
                              timeout=60, stdin=subprocess.DEVNULL)
        self.assertEqual(play.returncode, 0)
        deadline = time.time() + 10.0
        while time.time() < deadline and len(self.msgs["odom"]) < FRAMES:
            time.sleep(0.05)
        for s in subs:
            s.unregister()

        self.assertEqual(len(self.msgs["image"]), FRAMES)
        self.assertEqual(len(self.msgs["info"]), FRAMES)
        self.assertEqual(len(self.msgs["odom"]), FRAMES)
        self.assertEqual(len(self.msgs["depth"]), FRAMES)
        self.assertTrue(all(d.encoding == "32FC1" for d in self.msgs["depth"]))
        expected = [STAMP_OFFSET + k / FPS for k in range(FRAMES)]
        for name in ("image", "info", "depth", "odom"):
            stamps = [m.header.stamp.to_sec() for m in self.msgs[name]]
            for got, want in zip(stamps, expected):
                self.assertAlmostEqual(got, want, places=6, msg=name)
        for img in self.msgs["image"]:
            self.assertEqual(img.encoding, "mono8")
            self.assertEqual(img.header.frame_id, "camera_optical_frame")
            self.assertEqual(len(img.data), img.step * img.height)
        for odom in self.msgs["odom"]:
            self.assertEqual(odom.header.frame_id, "odom")
            self.assertEqual(odom.child_frame_id, "base_link")
        # A Pioneer drives forward at 0.5–1.5 m/s along base_link x.
        for odom in self.msgs["odom"][1:]:
            self.assertGreater(odom.twist.twist.linear.x, 0.45)
            self.assertLess(odom.twist.twist.linear.x, 1.55)
        self.assertGreaterEqual(len(self.msgs["tf"]), 1)
        t = self.msgs["tf"][0].transforms[0]
        self.assertEqual((t.header.frame_id, t.child_frame_id), ("base_link", "camera_optical_frame"))


if __name__ == "__main__":
    rospy.init_node("test_replay_ground_truth")
    rostest.rosrun("hfr_egomotion", "replay_ground_truth", ReplayGroundTruth)
