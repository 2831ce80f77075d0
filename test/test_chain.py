#!/usr/bin/env python3
"""rostest: the nodelet chain (GradientNodelet + EgomotionNodelet in one manager) on a rendered
Pioneer bag replayed at half speed. Every image after the first yields exactly one twist and
one odometry message with the image's stamp; the twist agrees with ground truth within the
core tests' tolerances; covariances are filled, finite and positive definite; frame ids follow
REP 105; and the egomotion nodelet receives the very gradient message the gradient nodelet
published (zero-copy, checked through the test-only debug_pointers topics). The 30 Hz parameter
set (config/6dof_30hz.yaml, depth feedback on) runs the chain on a rendered 30 Hz bag, and the car
set (config/car_30hz.yaml) on a rendered street bag gives what scripts/evaluate gives there."""
import json
import math
import os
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
from geometry_msgs.msg import TwistStamped, TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64, String
from hfr_egomotion.msg import CameraMotion

FRAMES = 121
SIZE = "256"


def run(args):
    subprocess.run(args, check=True, timeout=300, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


class Chain(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="hfr_chain_")
        tool = ["rosrun", "hfr_egomotion"]
        # A basis from a training sequence of another seed, as in the core tests.
        run(tool + ["render_sequence", "--out", cls.tmp + "/train", "--width", SIZE, "--height", SIZE,
                    "--frames", "120", "--seed", "31"])
        run(tool + ["make_basis", cls.tmp + "/train", "--mean-depth", "--out", cls.tmp + "/basis.json"])
        cls.bag = cls.tmp + "/test.bag"
        run(tool + ["render_sequence", "--out", cls.tmp + "/test", "--width", SIZE, "--height", SIZE,
                    "--frames", str(FRAMES), "--seed", "32", "--no-depth", "--bag", cls.bag])

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def setUp(self):
        self.got = {k: [] for k in ("image", "gt", "twist", "twc", "odom", "cam", "gptr", "eptr", "vis")}
        subs = [("/camera/image_raw", Image, "image"), ("/ground_truth/odom", Odometry, "gt"),
                ("/egomotion/twist", TwistStamped, "twist"),
                ("/egomotion/twist_with_covariance", TwistWithCovarianceStamped, "twc"),
                ("/egomotion/odom", Odometry, "odom"), ("/egomotion/camera_motion", CameraMotion, "cam"),
                ("/debug/gradient_pointers", String, "gptr"),
                ("/debug/egomotion_pointers", String, "eptr"),
                ("/gradients/image", Image, "vis")]  # as rviz subscribes to it
        self.subs = [rospy.Subscriber(t, c, lambda m, k=k: self.got[k].append(m), queue_size=500)
                     for t, c, k in subs]

    def launch_chain(self, extra, basis=None, config="pioneer.yaml"):
        p = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch",
                              "config:=" + os.path.join(os.path.dirname(__file__), "..", "config", config),
                              "basis_file:=" + (self.tmp + "/basis.json" if basis is None else basis)] + extra,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        # Bounded wait until the chain publishes and this test's subscribers are connected to it
        # (a slow machine takes a while to start a manager); then a margin for the chain's own
        # connections.
        deadline = time.time() + 60
        outputs = [s for s in self.subs if s.name.startswith("/egomotion/")]
        while time.time() < deadline and not all(s.get_num_connections() > 0 for s in outputs):
            time.sleep(0.2)
        time.sleep(2.0)
        return p

    def stop(self, p):
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)

    def replay(self, rate=0.5, bag=None, frames=FRAMES):
        # Nothing is published before every topic has a subscriber and a second has passed for
        # the others to connect: a frame lost to a late connection would fail the counts below.
        subprocess.run(["rosbag", "play", "-q", "-r", str(rate), "--wait-for-subscribers", "-d", "1",
                        bag or self.bag], check=True, timeout=240, stdin=subprocess.DEVNULL)
        deadline = time.time() + 20
        while time.time() < deadline and len(self.got["odom"]) < frames - 1:
            time.sleep(0.1)
        time.sleep(0.5)

    def replay_analytic(self, bag, frames, config, on_diagnostics, reported):
        """`bag` through the chain with `config` and no basis file, /diagnostics to
        `on_diagnostics`, waiting up to 5 s after the replay until `reported()` holds; checks one
        twist per image after the first and returns the images' stamps."""
        sub = rospy.Subscriber("/diagnostics", DiagnosticArray, on_diagnostics, queue_size=50)
        chain = self.launch_chain([], basis="", config=config)
        try:
            self.replay(rate=0.5, bag=bag, frames=frames)
            deadline = time.time() + 5
            while not reported() and time.time() < deadline:
                time.sleep(0.1)
        finally:
            self.stop(chain)
            sub.unregister()
        image_stamps = [m.header.stamp for m in self.got["image"]]
        self.assertEqual(len(image_stamps), frames)
        self.assertEqual([m.header.stamp for m in self.got["twist"]], image_stamps[1:])
        return image_stamps

    def test_30hz_set_with_depth_feedback(self):
        # config/6dof_30hz.yaml on a rendered 30 Hz hand-held bag, analytic constant-depth basis:
        # one twist per image after the first, the depth feedback reporting in the diagnostics,
        # and the angular velocity, once the map has formed (pairs 20-59), better than the
        # fixed basis gives.
        frames = 60
        bag = self.tmp + "/room30.bag"
        run(["rosrun", "hfr_egomotion", "render_sequence", "--out", self.tmp + "/room30", "--scene", "room",
             "--trajectory", "6dof", "--fps", "30", "--frames", str(frames), "--width", SIZE, "--height", SIZE,
             "--seed", "5", "--no-depth", "--bag", bag])
        measured, covariance_model = [], []

        def diagnostics(m):
            for st in m.status:
                for kv in st.values:
                    if kv.key == "depth feedback: share of grid nodes measured":
                        measured.append(float(kv.value))
                    if kv.key == "covariance model":
                        covariance_model.append(kv.value)
        image_stamps = self.replay_analytic(bag, frames, "6dof_30hz.yaml", diagnostics, lambda: measured)
        g = self.got
        self.assertTrue(measured, "no depth feedback in the diagnostics")
        self.assertGreater(measured[-1], 0.0)
        self.assertEqual(covariance_model[-1], "default")  # the analytic basis: uncalibrated, and said so
        truth = {m.header.stamp: m.twist.twist.angular for m in g["gt"]}
        est = {m.header.stamp: m.twist.angular for m in g["twist"]}
        later = [s for s in image_stamps[20:] if s in truth]
        e = np.array([[est[s].x - truth[s].x, est[s].y - truth[s].y, est[s].z - truth[s].z] for s in later])
        t = np.array([[truth[s].x, truth[s].y, truth[s].z] for s in later])
        rel = math.sqrt(np.mean(np.sum(e ** 2, 1)) / np.mean(np.sum(t ** 2, 1)))
        print("[ measured ] 30 Hz set with depth feedback: angular velocity relative rmse %.4f, nodes measured %.2f"
              % (rel, measured[-1]))
        # Measured 0.102 (0.14 of the nodes below a third of their starting uncertainty at this
        # 128x128 level); the same chain with depth_filter: false gave 0.129.
        self.assertLess(rel, 0.12)

    def test_car_set_on_a_street_bag_gives_what_scripts_evaluate_gives(self):
        # config/car_30hz.yaml on a rendered street (512x160, 80 deg, the camera 1.6 m above the
        # road, mounted through the bag's tf_static): the nodelets find the ground-plane basis,
        # the ground_vehicle DOF and the schedule from the mounting, the camera_info and the
        # frame rate as `evaluate` does from the sequence folder with its defaults, so the chain's
        # twists are evaluate's estimates, frame by frame.
        frames = 40
        seq, bag = self.tmp + "/street", self.tmp + "/street.bag"
        run(["rosrun", "hfr_egomotion", "render_sequence", "--out", seq, "--scene", "street", "--fps", "30",
             "--frames", str(frames), "--width", "512", "--height", "160", "--seed", "7", "--no-depth",
             "--bag", bag])
        run(["rosrun", "hfr_egomotion", "evaluate", seq, "--format", "render", "--methods", "hfr_egomotion",
             "--json", self.tmp + "/street.json", "--pairs-csv", self.tmp + "/street.csv"])
        with open(self.tmp + "/street.json") as f:
            ev = json.load(f)
        self.assertEqual(ev["dofs"], "vx,vz,wx,wy,wz")
        self.assertIn("ground_plane", ev["basis_provenance"])
        expected = {}
        with open(self.tmp + "/street.csv") as f:
            head = f.readline().strip().split(",")
            for line in f:
                row = dict(zip(head, line.strip().split(",")))
                expected[int(row["frame"])] = [float(row[k]) for k in ("vx", "vy", "vz", "wx", "wy", "wz")]
        schedule, pitch = [], []

        def diagnostics(m):
            for st in m.status:
                if st.name.endswith("egomotion: estimator"):
                    schedule.extend(kv.value for kv in st.values if kv.key == "schedule")
                    pitch.extend(float(kv.value) for kv in st.values
                                 if kv.key == "depth feedback: body pitch over the road (deg)")
        image_stamps = self.replay_analytic(bag, frames, "car_30hz.yaml", diagnostics, lambda: schedule)
        g = self.got
        self.assertTrue(schedule)
        self.assertEqual(schedule[-1], ev["schedule"])
        # The car set follows the body's pitch over the road: finite, a car's few tenths of a degree
        # (the renderer's dives and bumps), not the mounting's 0 throughout.
        self.assertTrue(pitch)
        self.assertTrue(all(abs(p) < 5.0 for p in pitch), pitch)
        self.assertTrue(any(p != 0.0 for p in pitch), pitch)
        t0 = image_stamps[0]
        worst = 0.0
        for m in g["twist"]:
            k = int(round((m.header.stamp - t0).to_sec() * 30.0))
            t = m.twist
            got = [t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z]
            self.assertEqual(got[1], 0.0)  # no sideways slip estimated
            worst = max(worst, max(abs(a - b) for a, b in zip(got, expected[k])))
        h = ev["methods"]["hfr_egomotion"]
        print("[ measured ] car set on the street: largest difference to evaluate's estimates %.2e; evaluate: "
              "rotation median %.3f deg, direction %.2f deg, forward speed relative RMSE %.3f"
              % (worst, h["rotation_error_deg_median"], h["translation_direction_deg_median"],
                 h["forward_velocity_rmse_rel"]))
        self.assertLess(worst, 1e-4)
        self.assertLess(h["rotation_error_deg_median"], 0.2)

    def test_chain_on_a_rendered_bag(self):
        chain = self.launch_chain(["debug_pointers:=true"])
        try:
            self.replay()
        finally:
            self.stop(chain)
        g = self.got
        self.assertEqual(len(g["image"]), FRAMES)
        image_stamps = [m.header.stamp for m in g["image"]]
        for key in ("twist", "twc", "odom"):
            self.assertEqual(len(g[key]), FRAMES - 1, key)
            self.assertEqual([m.header.stamp for m in g[key]], image_stamps[1:], key)
        for m in g["twist"] + g["twc"]:
            self.assertEqual(m.header.frame_id, "base_link")
        for m in g["odom"]:
            self.assertEqual((m.header.frame_id, m.child_frame_id), ("odom", "base_link"))
        for m in g["twc"][:5] + g["odom"][-5:]:
            cov = np.array(m.twist.covariance).reshape(6, 6)
            self.assertTrue(np.all(np.isfinite(cov)))
            self.assertGreater(np.linalg.eigvalsh(0.5 * (cov + cov.T)).min(), 0.0)
        pose_cov = np.array(g["odom"][-1].pose.covariance).reshape(6, 6)
        self.assertGreater(np.linalg.eigvalsh(0.5 * (pose_cov + pose_cov.T)).min(), 0.0)
        # The camera's view of each estimate, for the depth stages: one per twist, stamped and
        # framed like the image, over the interval between the two images, the covariance filled.
        self.assertEqual([m.header.stamp for m in g["cam"]], image_stamps[1:])
        image_frame = g["image"][0].header.frame_id
        for k, m in enumerate(g["cam"]):
            self.assertEqual(m.header.frame_id, image_frame)
            self.assertAlmostEqual(m.dt, (image_stamps[k + 1] - image_stamps[k]).to_sec(), places=9)
            self.assertEqual(list(m.dofs), ["vx", "wy", "wz"])
            cov = np.array(m.covariance).reshape(6, 6)
            self.assertTrue(np.all(np.isfinite(cov)))
            self.assertGreater(np.trace(cov), 0.0)
            self.assertGreater(np.linalg.eigvalsh(0.5 * (cov + cov.T)).min(), -1e-15)

        # Accuracy against ground truth, matched by stamp (the core tests' tolerances).
        truth = {m.header.stamp: m.twist.twist for m in g["gt"]}
        est = {m.header.stamp: m.twist for m in g["twist"]}
        stamps = [s for s in image_stamps[1:] if s in truth]
        self.assertEqual(len(stamps), FRAMES - 1)
        rel = {}
        for name, get in (("vx", lambda t: t.linear.x), ("wy", lambda t: t.angular.y), ("wz", lambda t: t.angular.z)):
            e = np.array([get(est[s]) - get(truth[s]) for s in stamps])
            t = np.array([get(truth[s]) for s in stamps])
            rel[name] = math.sqrt(np.mean(e ** 2) / np.mean(t ** 2))
        print("[ measured ] chain relative rmse:", rel)
        self.assertLess(rel["vx"], 0.08)
        self.assertLess(rel["wy"], 0.08)
        self.assertLess(rel["wz"], 0.12)
        for s in stamps:  # the DOF a Pioneer does not estimate are published as zero
            self.assertEqual(est[s].linear.y, 0.0)

        # The visualisation (pioneer.yaml: gradients from level 1 on) shows that level: Dx, Dy
        # and Dt of a textured scene, not a uniform picture.
        self.assertGreater(len(g["vis"]), FRAMES // 2)
        half = int(SIZE) // 2
        for m in g["vis"][-3:]:
            self.assertEqual((m.width, m.height, m.encoding), (half, half, "rgb8"))
            px = np.frombuffer(m.data, dtype=np.uint8).reshape(half, half, 3)
            for ch in range(3):
                self.assertGreater(px[:, :, ch].std(), 2.0, "channel %d" % ch)

        # Zero-copy: the egomotion nodelet saw the gradient nodelet's message at the same address.
        gp = dict(m.data.split() for m in g["gptr"])
        ep = dict(m.data.split() for m in g["eptr"])
        self.assertEqual(len(gp), FRAMES)
        self.assertEqual(set(gp), set(ep))
        for stamp, address in gp.items():
            self.assertEqual(ep[stamp], address)

    def test_standalone_nodes_with_identity_rectification_match_the_chain(self):
        chain = self.launch_chain([])
        try:
            self.replay()
        finally:
            self.stop(chain)
        from_chain = {m.header.stamp: m.twist for m in self.got["twist"]}
        for k in self.got:
            self.got[k].clear()
        # Separate processes exchange gradient messages over TCP: replay at 30 Hz. The rendered
        # camera has no distortion, so rectification (exercised here) must change nothing but
        # float rounding: the chain builds its pyramid from the 8-bit image in one pass, the
        # rectifying node from the remapped float image (the same filters; the twists differed
        # by about 4e-8 m/s).
        nodes = self.launch_chain(["standalone:=true", "rectify:=true"])
        try:
            self.replay(rate=0.25)
        finally:
            self.stop(nodes)
        from_nodes = {m.header.stamp: m.twist for m in self.got["twist"]}
        self.assertEqual(len(from_chain), FRAMES - 1)
        self.assertEqual(set(from_nodes), set(from_chain))
        for s, t in from_chain.items():
            n = from_nodes[s]
            for a, b in ((t.linear.x, n.linear.x), (t.angular.y, n.angular.y), (t.angular.z, n.angular.z)):
                self.assertAlmostEqual(a, b, places=6)

    def test_a_bag_camera_in_the_manager_feeds_the_chain(self):
        # BagCameraNodelet (scripts/demo's in-manager replay) loaded into the chain's manager:
        # every image after the first gives one twist with its stamp, and the camera reports its
        # own CPU time when the bag is done.
        cpu = []
        sub = rospy.Subscriber("/bag_camera/cpu_seconds", Float64, lambda m: cpu.append(m.data))
        chain = self.launch_chain([])
        loader = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/BagCameraNodelet",
                                   "hfr_egomotion_manager", "__name:=bag_camera", "_bag:=" + self.bag, "_rate:=0.5"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            deadline = time.time() + 120
            while not cpu and time.time() < deadline:
                time.sleep(0.2)
            deadline = time.time() + 10
            while len(self.got["twist"]) < FRAMES - 1 and time.time() < deadline:
                time.sleep(0.1)
        finally:
            self.stop(loader)
            self.stop(chain)
            sub.unregister()
        with rosbag.Bag(self.bag) as b:
            stamps = [m.header.stamp for _, m, _ in b.read_messages(topics=["/camera/image_raw"])]
        self.assertEqual(len(cpu), 1)
        self.assertGreater(cpu[0], 0.0)
        self.assertEqual([m.header.stamp for m in self.got["twist"]], stamps[1:])

    def test_a_basis_for_another_camera_is_refused_with_the_reason(self):
        with open(self.tmp + "/basis.json") as f:
            basis = json.load(f)
        basis["image_width"] = 300
        wrong = self.tmp + "/wrong_basis.json"
        with open(wrong, "w") as f:
            json.dump(basis, f)
        status = {}

        def on_diag(msg):
            for s in msg.status:
                if s.name.endswith("egomotion: estimator"):
                    status["level"], status["message"] = s.level, s.message
        sub = rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=50)
        chain = self.launch_chain([], basis=wrong)
        try:
            self.replay(rate=1.0)
            time.sleep(1.5)  # a diagnostics period
        finally:
            self.stop(chain)
            sub.unregister()
        self.assertEqual(len(self.got["twist"]), 0)
        self.assertEqual(status.get("level"), 2)  # ERROR
        self.assertIn("is for 300x256 images, camera_info says 256x256", status.get("message", ""))


if __name__ == "__main__":
    rospy.init_node("test_chain")
    rostest.rosrun("hfr_egomotion", "chain", Chain)
