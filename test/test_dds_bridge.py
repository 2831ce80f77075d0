#!/usr/bin/env python3
"""rostest: the chain (egomotion.launch, one manager, the analytic basis of config/pioneer.yaml)
on a rendered 512x512 120 Hz bag with hfr_egomotion/DdsBridgeNodelet loaded into the manager on
a random DDS domain, and dds_echo (the package's Fast DDS reader, a separate process, reliable
keep-all) started first. Every twist the chain publishes on ROS 1 arrives on
rt/egomotion/twist_with_covariance with its stamp, frame id, values and covariance equal after
conversion; odometry and tf arrive on rt/egomotion/odom and rt/tf; and every socket the bridge
adds to the manager is bound to 127.0.0.1 (the manager's own ROS 1 sockets, there before the
bridge, are out of scope; DDS here is UDP only, so the new UDP sockets and listening TCP
sockets are the bridge's)."""
import json
import os
import random
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Odometry

FRAMES = 121


def sockets(pid):
    """{inode: (proto, local address hex, state)} of the UDP and TCP sockets of process `pid`."""
    inodes = set()
    fd = "/proc/%d/fd" % pid
    for f in os.listdir(fd):
        try:
            link = os.readlink(os.path.join(fd, f))
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    out = {}
    for proto in ("udp", "udp6", "tcp", "tcp6"):
        with open("/proc/%d/net/%s" % (pid, proto)) as f:
            next(f)
            for line in f:
                p = line.split()
                if p[9] in inodes:
                    out[p[9]] = (proto, p[1].split(":")[0], p[3])
    return out


def loopback(addr):
    return addr in ("0100007F", "00000000000000000000000001000000")


class Reader:
    """dds_echo in the background: its JSON lines, and whether it has matched a writer."""

    def __init__(self, args):
        self.lines, self.matched = [], threading.Event()
        self.proc = subprocess.Popen(["rosrun", "hfr_egomotion", "dds_echo"] + args, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        threading.Thread(target=self._out, daemon=True).start()
        threading.Thread(target=self._err, daemon=True).start()

    def _out(self):
        for line in self.proc.stdout:
            self.lines.append(json.loads(line))

    def _err(self):
        for line in self.proc.stderr:
            if "matched" in line:
                self.matched.set()

    def finish(self, timeout):
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        time.sleep(0.2)
        return self.lines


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
            before = sockets(manager)
            readers = [Reader(["--domain", str(domain), "--keep-all", "--count", str(FRAMES - 1), "--timeout", "240"]),
                       Reader(["--domain", str(domain), "--topic", "odom", "--keep-all", "--timeout", "240",
                               "--count", str(FRAMES - 1)]),
                       Reader(["--domain", str(domain), "--topic", "tf", "--keep-all", "--timeout", "240",
                               "--count", "1"])]
            bridge = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/DdsBridgeNodelet",
                                       "hfr_egomotion_manager", "__name:=dds_bridge", "_domain_id:=%d" % domain],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
            for r in readers:
                self.assertTrue(r.matched.wait(60), "a DDS reader did not match the bridge on domain %d" % domain)
            added = {k: v for k, v in sockets(manager).items() if k not in before}
            time.sleep(1.0)
            subprocess.run(["rosbag", "play", "-q", "-r", "0.5", "--wait-for-subscribers", "-d", "1", self.bag],
                           check=True, timeout=300, stdin=subprocess.DEVNULL)
            time.sleep(2.0)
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
        self.assertEqual([v for v in bridge_sockets if not loopback(v[1])], [])
        self.assertEqual(len(twists), FRAMES - 1)
        dds_twists, dds_odoms, dds_tf = got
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
        self.assertTrue(dds_tf)
        self.assertTrue(any(t["child_frame_id"] == odoms[0].child_frame_id for t in dds_tf[0]["transforms"]),
                        dds_tf[0])


if __name__ == "__main__":
    rospy.init_node("test_dds_bridge_chain")
    rostest.rosrun("hfr_egomotion", "dds_bridge_chain", DdsBridge)
