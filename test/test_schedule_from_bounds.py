#!/usr/bin/env python3
"""rostest: the egomotion nodelet starts its schedule as coarse as the motion bounds need at the
camera's size and frame rate. config/6dof.yaml's schedule is 1:2; a 512x160 camera with an 80 deg
field of view (fx 305 px) at 10 Hz sees up to 181 px of flow at its side edges under the default
bounds, which wants level 4; the 160-pixel side keeps 16 px down to level 3, so the nodelet runs
3:3,2:3,1:2, and reports it in its diagnostics. Twists come out at that schedule."""
import math
import time
import unittest

import numpy as np
import rospy
import rostest

from camera_messages import CameraFeed, camera_messages

W, H = 512, 160
FX = (W / 2.0) / math.tan(math.radians(40.0))


def texture(shift):
    """A smooth random texture moved sideways by `shift` pixels."""
    rng = np.random.RandomState(3)
    base = rng.rand(H // 8 + 2, W // 8 + 20)
    xs = (np.arange(W) + shift) / 8.0
    ys = np.arange(H) / 8.0
    x0, y0 = xs.astype(int), ys.astype(int)
    fx, fy = xs - x0, ys - y0
    a = base[y0][:, x0] * (1 - fx) + base[y0][:, x0 + 1] * fx
    b = base[y0 + 1][:, x0] * (1 - fx) + base[y0 + 1][:, x0 + 1] * fx
    return (255 * (a * (1 - fy)[:, None] + b * fy[:, None])).astype(np.uint8)


class ScheduleFromBounds(unittest.TestCase):
    def test_the_schedule_starts_where_the_bounds_need(self):
        feed = CameraFeed()
        self.assertTrue(feed.connected())
        for k in range(6):
            img, info = camera_messages(50.0 + k * 0.1, texture(3.0 * k).tobytes(), W, H, fx=FX)
            feed.send(img, info)
            time.sleep(0.1)
        deadline = time.time() + 10
        while time.time() < deadline and len(feed.odom) < 5:
            time.sleep(0.1)
        time.sleep(1.5)  # the diagnostics' next period
        self.assertEqual(len(feed.odom), 5, "every frame after the first is estimated")
        status = feed.status("egomotion: estimator")
        self.assertTrue(status, sorted(feed.diag))
        self.assertEqual(status[0].get("schedule"), "3:3,2:3,1:2", status[0])


if __name__ == "__main__":
    rospy.init_node("test_schedule_from_bounds")
    rostest.rosrun("hfr_egomotion", "schedule_from_bounds", ScheduleFromBounds)
