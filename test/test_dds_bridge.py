#!/usr/bin/env python3
"""rostest: the chain (egomotion.launch, one manager, the analytic basis of config/pioneer.yaml)
on a rendered 512x512 120 Hz bag with hfr_egomotion/DdsBridgeNodelet loaded into the manager on
a random DDS domain, and dds_echo (the package's Fast DDS reader, a separate process, reliable
keep-all) started first. Every twist the chain publishes on ROS 1 arrives on
rt/egomotion/twist_with_covariance with its stamp, frame id, values and covariance equal after
conversion; odometry and tf arrive on rt/egomotion/odom and rt/tf, and depth images
(~publish_depth) on rt/depth/image with their bytes; and every socket the bridge
adds to the manager is bound to 127.0.0.1 (the manager's own ROS 1 sockets, there before the
bridge, are out of scope; DDS here is UDP only, so the new UDP sockets and listening TCP
sockets are the bridge's)."""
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
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "scripts"))
from dds_helpers import DdsEcho, non_loopback, socket_addresses  # noqa: E402

FRAMES = 121
DEPTH_IMAGES = 5


def fnv1a64(data):
    h = 1469598103934665603
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


class DdsBridge(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="hfr_dds_bridge_")
        cls.bag = cls.tmp + "/test.bag"
        subprocess.run(["rosrun", "hfr_egomotion", "render_sequence", "--out", cls.tmp + "/seq", "--frames",
                        str(FRAMES), "--seed", "41", "--no-depth", "--bag", cls.bag],
                       check=True, timeout=300, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_every_twist_reaches_a_dds_reader(self):
        domain = random.randint(100, 199)  # runs side by side do not meet
        twists, odoms = [], []
        subs = [rospy.Subscriber("/egomotion/twist_with_covariance", TwistWithCovarianceStamped, twists.append,
                                 queue_size=500),
                rospy.Subscriber("/egomotion/odom", Odometry, odoms.append, queue_size=500),
                # rosbag play --wait-for-subscribers waits for one of each of the bag's topics
                rospy.Subscriber("/ground_truth/odom", Odometry, lambda m: None, queue_size=10)]
        here = os.path.dirname(__file__)
        chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch",
                                  "config:=" + os.path.join(here, "..", "config", "pioneer.yaml")],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        bridge = None
        readers = []
        try:
            deadline = time.time() + 60
            while time.time() < deadline and not all(s.get_num_connections() > 0 for s in subs):
                time.sleep(0.2)
            manager = int(subprocess.check_output(["pgrep", "-f", "__name:=hfr_egomotion_manager"]).split()[0])
            before = socket_addresses(manager)
            readers = [DdsEcho(["--domain", str(domain), "--keep-all", "--count", str(FRAMES - 1), "--timeout", "240"]),
                       DdsEcho(["--domain", str(domain), "--topic", "odom", "--keep-all", "--timeout", "240",
                               "--count", str(FRAMES - 1)]),
                       DdsEcho(["--domain", str(domain), "--topic", "tf", "--keep-all", "--timeout", "240",
                               "--count", "1"])]
            # The depth images reliable for the test (the bridge's default is best effort).
            readers.append(DdsEcho(["--domain", str(domain), "--topic", "depth", "--keep-all", "--timeout", "240",
                                    "--count", str(DEPTH_IMAGES)]))
            bridge = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/DdsBridgeNodelet",
                                       "hfr_egomotion_manager", "__name:=dds_bridge", "_domain_id:=%d" % domain,
                                       "_publish_depth:=true", "_depth_reliability:=reliable"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            for r in readers:
                self.assertTrue(r.matched.wait(60), "a DDS reader did not match the bridge on domain %d" % domain)
            added = {k: v for k, v in socket_addresses(manager).items() if k not in before}
            time.sleep(1.0)
            subprocess.run(["rosbag", "play", "-q", "-r", "0.5", "--wait-for-subscribers", "-d", "1", self.bag],
                           check=True, timeout=300, stdin=subprocess.DEVNULL)
            time.sleep(2.0)
            # Depth images (the depth stages' topic; this chain has none): the test's own, 32FC1.
            depth_pub = rospy.Publisher("/depth/image", Image, queue_size=10)
            deadline = time.time() + 30
            while depth_pub.get_num_connections() == 0 and time.time() < deadline:
                time.sleep(0.1)
            sent = []
            for i in range(DEPTH_IMAGES):
                z = np.random.default_rng(i).uniform(0.5, 5.0, (64, 48)).astype(np.float32)
                z[0, i] = np.nan  # unknown pixels travel as NaN
                m = Image(height=64, width=48, encoding="32FC1", step=48 * 4, data=z.tobytes())
                m.header.stamp = rospy.Time(2000 + i)
                m.header.frame_id = "camera_optical"
                depth_pub.publish(m)
                sent.append(m)
                time.sleep(0.2)
            got = [r.finish(60) for r in readers]
        finally:
            for p in (bridge, chain):
                if p is None:
                    continue
                os.killpg(p.pid, signal.SIGINT)
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
            for r in readers:
                if r.proc.poll() is None:
                    r.proc.kill()
            for s in subs:
                s.unregister()
        # The bridge's sockets: UDP, or listening TCP, added to the manager; all on 127.0.0.1.
        bridge_sockets = [v for v in added.values() if v[0].startswith("udp") or v[2] == "0A"]
        print("[ measured ] bridge sockets: %s" % sorted(bridge_sockets))
        self.assertTrue(bridge_sockets)
        self.assertEqual(non_loopback(bridge_sockets), [])
        self.assertEqual(len(twists), FRAMES - 1)
        dds_twists, dds_odoms, dds_tf, dds_depth = got
        print("[ measured ] ROS 1 twists %d, DDS twists %d, DDS odometry %d, DDS tf %d"
              % (len(twists), len(dds_twists), len(dds_odoms), len(dds_tf)))
        self.assertEqual(len(dds_twists), len(twists))
        for a, b in zip(twists, dds_twists):
            self.assertEqual((a.header.stamp.secs, a.header.stamp.nsecs), (b["sec"], b["nanosec"]))
            self.assertEqual(a.header.frame_id, b["frame_id"])
            self.assertEqual([a.twist.twist.linear.x, a.twist.twist.linear.y, a.twist.twist.linear.z], b["linear"])
            self.assertEqual([a.twist.twist.angular.x, a.twist.twist.angular.y, a.twist.twist.angular.z],
                             b["angular"])
            self.assertEqual(list(a.twist.covariance), b["covariance"])
        self.assertEqual(len(dds_odoms), len(odoms))
        for a, b in zip(odoms, dds_odoms):
            self.assertEqual((a.header.stamp.secs, a.header.stamp.nsecs), (b["sec"], b["nanosec"]))
            self.assertEqual((a.header.frame_id, a.child_frame_id), (b["frame_id"], b["child_frame_id"]))
            p = a.pose.pose.position
            self.assertEqual([p.x, p.y, p.z], b["position"])
        self.assertEqual(len(dds_depth), DEPTH_IMAGES)
        for a, b in zip(sent, dds_depth):
            self.assertEqual((a.header.stamp.secs, a.header.frame_id, a.width, a.height, a.encoding, a.step),
                             (b["sec"], b["frame_id"], b["width"], b["height"], b["encoding"], b["step"]))
            self.assertEqual(str(fnv1a64(a.data)), b["fnv1a64"])
        self.assertTrue(dds_tf)
        self.assertTrue(any(t["child_frame_id"] == odoms[0].child_frame_id for t in dds_tf[0]["transforms"]),
                        dds_tf[0])


if __name__ == "__main__":
    rospy.init_node("test_dds_bridge_chain")
    rostest.rosrun("hfr_egomotion", "dds_bridge_chain", DdsBridge)
