#!/usr/bin/env python3
"""rostest: the chain on a looping bag under simulated time (`rosbag play -l --clock`,
use_sim_time). Each loop's time jump back restarts the estimator and the odometry: every image
of every loop after its first gives one twist (the first frame of a loop is not lost), each
loop's odometry starts again at the identity and repeats the first loop's, /tf goes forward
within a loop with one transform per twist; and the diagnostics keep coming after the jumps,
with rate windows that start again at each jump instead of reporting a rate over a window that
reaches back before it."""
import os
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import rosbag
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from tf2_msgs.msg import TFMessage

FRAMES = 180  # 1.5 s a loop at 120 Hz
LOOPS = 3  # complete loops checked; the replay runs into a fourth


def split_loops(stamps):
    """Splits a stamp sequence where it goes back in time."""
    loops = [[]]
    for s in stamps:
        if loops[-1] and s < loops[-1][-1]:
            loops.append([])
        loops[-1].append(s)
    return loops


class BagLoop(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="hfr_loop_")
        cls.bag = cls.tmp + "/loop.bag"
        subprocess.run(["rosrun", "hfr_egomotion", "render_sequence", "--out", cls.tmp + "/seq", "--width", "128",
                        "--height", "128", "--frames", str(FRAMES), "--seed", "41", "--no-depth", "--bag", cls.bag],
                       check=True, timeout=300, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with rosbag.Bag(cls.bag) as b:
            cls.image_stamps = [m.header.stamp for _, m, _ in b.read_messages(topics=["/camera/image_raw"])]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_loops(self):
        self.assertEqual(len(self.image_stamps), FRAMES)
        odom, tf, diag = [], [], []
        subs = [rospy.Subscriber("/egomotion/odom", Odometry, lambda m: odom.append((time.time(), m)), queue_size=1000),
                rospy.Subscriber("/tf", TFMessage, tf.append, queue_size=1000),
                rospy.Subscriber("/diagnostics", DiagnosticArray, lambda m: diag.append((time.time(), m)),
                                 queue_size=200)]
        deadline = time.time() + 60
        while time.time() < deadline and subs[0].get_num_connections() == 0:
            time.sleep(0.2)
        time.sleep(2.0)
        # The camera topics only (nothing waits for the ground truth's), after a delay for the
        # chain's subscribers to connect.
        play = subprocess.Popen(["rosbag", "play", "-q", "-l", "--clock", "-d", "2", self.bag, "--topics",
                                 "/camera/image_raw", "/camera/camera_info", "/tf_static"],
                                stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            deadline = time.time() + 60
            while time.time() < deadline and len(split_loops([m.header.stamp for _, m in odom])) <= LOOPS:
                time.sleep(0.1)
            time.sleep(1.5)  # a few diagnostics periods into the last loop
        finally:
            os.killpg(play.pid, signal.SIGINT)
            try:
                play.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
            try:
                os.killpg(play.pid, signal.SIGKILL)  # rosbag's player, if the wrapper left it
            except ProcessLookupError:
                pass
            for s in subs:
                s.unregister()

        arrivals = [t for t, _ in odom]
        odom = [m for _, m in odom]
        loops = split_loops([m.header.stamp for m in odom])
        self.assertGreater(len(loops), LOOPS, "the bag did not loop %d times" % LOOPS)
        for k in range(LOOPS):
            # Every frame after a loop's first has its estimate: the first frame of each loop
            # reaches the estimator (it restarts on it).
            self.assertEqual(loops[k], self.image_stamps[1:], "loop %d" % (k + 1))
        # The odometry restarts at each jump back and repeats the first loop's path.
        by_loop = [odom[sum(len(l) for l in loops[:k]):][:FRAMES - 1] for k in range(LOOPS)]
        for k in range(1, LOOPS):
            self.assertEqual(len(by_loop[k]), FRAMES - 1)
            for a, b in zip(by_loop[0], by_loop[k]):
                pa, pb = a.pose.pose.position, b.pose.pose.position
                self.assertLess(abs(pa.x - pb.x) + abs(pa.y - pb.y) + abs(pa.z - pb.z), 1e-6, "loop %d" % (k + 1))
        # /tf: the odometry's transform, one per estimate, forward within each loop.
        tf_stamps = [t.header.stamp for m in tf for t in m.transforms if t.child_frame_id == odom[0].child_frame_id]
        tf_loops = split_loops(tf_stamps)
        for k in range(LOOPS):
            self.assertEqual(tf_loops[k], self.image_stamps[1:], "tf, loop %d" % (k + 1))
        # Diagnostics keep coming after the first jump back (they stopped for good there), from
        # both nodelets, and the rate windows start again at the jumps.
        jump = arrivals[len(loops[0])]  # when the first estimate of loop 2 came
        later = [m for t, m in diag if t > jump + 0.6]
        # Each nodelet publishes every 0.5 s: at least half of that after the jump.
        self.assertGreater(len(later), (time.time() - jump) / 0.5 * 2 * 0.5, "diagnostics stopped after the jump")
        names = {s.name for m in later for s in m.status}
        for name in ("gradients: frames", "egomotion: estimator", "egomotion: output rate"):
            self.assertIn(name, names)
        rates = [{kv.key: kv.value for kv in s.values} for m in later for s in m.status
                 if s.name == "egomotion: output rate"]
        self.assertGreaterEqual(int(rates[-1]["window restarts (time went back)"]), LOOPS)
        # Over a window after a jump the rate is the bag's, 120 Hz (not a rate over the whole run).
        measured = [float(r["actual frequency (Hz)"]) for r in rates if float(r["duration of window (s)"]) > 0.4]
        self.assertTrue(measured, rates)
        for hz in measured:
            self.assertGreater(hz, 80.0)
            self.assertLess(hz, 160.0)


if __name__ == "__main__":
    rospy.init_node("test_bag_loop")
    rostest.rosrun("hfr_egomotion", "bag_loop", BagLoop)
