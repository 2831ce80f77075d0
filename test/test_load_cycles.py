#!/usr/bin/env python3
"""rostest: 100 load/unload cycles of each of the package's nodelets in one manager, through the
manager's own services (as `nodelet load` and `nodelet unload` call them). In each cycle the
chain estimates from a few frames before it is unloaded. Nothing crashes, every load succeeds,
and the manager's resident memory grows by under 2 MB from cycle 10 to cycle 100."""
import os
import time
import unittest
import xmlrpc.client

import numpy as np
import rosgraph
import rospy
import rostest
from nav_msgs.msg import Odometry
from nodelet.srv import NodeletLoad, NodeletUnload
from sensor_msgs.msg import CameraInfo, Image

from camera_messages import camera_messages

MANAGER = "/cycle_manager"
CYCLES = 100
NODELETS = [("gradients", "hfr_egomotion/GradientNodelet"), ("egomotion", "hfr_egomotion/EgomotionNodelet"),
            ("translational_flow", "hfr_egomotion/TranslationalFlowNodelet"),
            ("depth", "hfr_egomotion/DepthMapNodelet"), ("dds_bridge", "hfr_egomotion/DdsBridgeNodelet")]
W, H = 128, 96


def rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


class LoadCycles(unittest.TestCase):
    def test_cycles(self):
        rospy.wait_for_service(MANAGER + "/load_nodelet", timeout=60)
        load = rospy.ServiceProxy(MANAGER + "/load_nodelet", NodeletLoad)
        unload = rospy.ServiceProxy(MANAGER + "/unload_nodelet", NodeletUnload)
        uri = rosgraph.Master("/test_load_cycles").lookupNode(MANAGER)
        pid = xmlrpc.client.ServerProxy(uri).getPid("/test_load_cycles")[2]
        img_pub = rospy.Publisher("/image_raw", Image, queue_size=10)
        info_pub = rospy.Publisher("/camera_info", CameraInfo, queue_size=10)
        odom = []
        rospy.Subscriber("/egomotion/odom", Odometry, odom.append, queue_size=100)
        rng = np.random.RandomState(3)
        base = (40 + 170 * rng.rand(H, W + 64)).astype(np.uint8)
        stamp, rss = 1000.0, {}
        estimated_cycles = 0
        for cycle in range(1, CYCLES + 1):
            for name, kind in NODELETS:
                self.assertTrue(load(name=name, type=kind, remap_source_args=[], remap_target_args=[], my_argv=[],
                                     bond_id="").success, "cycle %d: %s did not load" % (cycle, name))
            deadline = time.time() + 10
            while time.time() < deadline and img_pub.get_num_connections() == 0:
                time.sleep(0.02)
            n0, shift = len(odom), 0
            deadline = time.time() + 5
            while time.time() < deadline and len(odom) == n0:
                stamp += 1.0 / 120
                shift += 1
                img, info = camera_messages(stamp, np.ascontiguousarray(base[:, shift % 64:shift % 64 + W]).tobytes(),
                                            W, H)
                info_pub.publish(info)
                img_pub.publish(img)
                time.sleep(0.02)
            estimated_cycles += len(odom) > n0
            for name, _ in reversed(NODELETS):
                self.assertTrue(unload(name=name).success, "cycle %d: %s did not unload" % (cycle, name))
            stamp += 10.0  # the next cycle's chain starts from scratch anyway
            if cycle in (10, CYCLES):
                time.sleep(0.5)
                rss[cycle] = rss_kib(pid)
        growth = rss[CYCLES] - rss[10]
        print("load_cycles: cycles=%d estimated_in=%d rss_cycle10_kb=%d rss_cycle100_kb=%d growth_kb=%d"
              % (CYCLES, estimated_cycles, rss[10], rss[CYCLES], growth), flush=True)
        self.assertEqual(estimated_cycles, CYCLES)
        # Under AddressSanitizer (scripts/test --sanitize) freed memory waits in its quarantine
        # (up to 256 MB), so the resident size says nothing of leaks there.
        if "libasan" not in os.environ.get("HFR_MANAGER_PREFIX", ""):
            self.assertLess(growth, 2048)


if __name__ == "__main__":
    rospy.init_node("test_load_cycles")
    rostest.rosrun("hfr_egomotion", "load_cycles", LoadCycles)
