#!/usr/bin/env python3
"""rostest: images that come before the base-to-camera transform (a bag plays tf_static with its
first image; here the test sends it after five frames). The latest of them is kept and the
estimator starts on it once the transform is known: the first twist is for the first frame after
the transform, and only the four frames the kept one replaced are counted as dropped."""
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from camera_messages import CameraFeed, camera_messages
from test_bad_input import H, W, texture

PERIOD = 1.0 / 30.0


class LateTransform(unittest.TestCase):
    def test_the_last_frame_before_the_transform_starts_the_estimator(self):
        feed = CameraFeed()
        self.assertTrue(feed.connected())
        stamps = []

        def send(k):
            img, info = camera_messages(100.0 + k * PERIOD, texture(k * 0.5).tobytes(), W, H)
            feed.send(img, info)
            stamps.append(img.header.stamp)
            time.sleep(0.1)

        for k in range(5):  # no transform yet
            send(k)
        time.sleep(0.5)
        tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)
        t = TransformStamped()
        t.header.stamp = rospy.Time.from_sec(0.0)
        t.header.frame_id = "base_link"
        t.child_frame_id = "camera_optical_frame"
        t.transform.translation.x, t.transform.translation.z = 0.1, 0.4
        # REP 103 body to optical: x right, y down, z forward.
        t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w = -0.5, 0.5, -0.5, 0.5
        tf_static.publish(TFMessage(transforms=[t]))
        time.sleep(1.0)
        for k in range(5, 10):
            send(k)
        deadline = time.time() + 10
        while time.time() < deadline and len(feed.odom) < 5:
            time.sleep(0.1)
        time.sleep(1.5)  # the diagnostics' next period
        self.assertEqual([m.header.stamp for m in feed.odom], stamps[5:],
                         "frame 4, kept while the transform was missing, starts the estimator")
        drops = feed.status("egomotion: estimator")
        self.assertTrue(drops, sorted(feed.diag))
        self.assertEqual(drops[0].get("dropped: no base-to-camera transform"), "4", drops[0])


if __name__ == "__main__":
    rospy.init_node("test_late_transform")
    rostest.rosrun("hfr_egomotion", "late_transform", LateTransform)
