#!/usr/bin/env python3
"""The ROS part of scripts/demo: replays a rendered 120 Hz bag through the nodelet chain with
`rosbag play -r 1 --wait-for-subscribers` (wall time, no sim time) and adds a `ros` section to
the demo's JSON summary, measured from inside the process (the nodelets' diagnostics) and from
the published topics, with the CPU time and memory of the chain's processes (/proc) during the
replay; a second replay checks that the memory does not grow. A third replay loads the bag as a
camera into the chain's own manager (hfr_egomotion/BagCameraNodelet), as a camera driver
nodelet would be: the chain's CPU use without the TCP transport from another process (the
camera nodelet's own CPU time, reading the bag, is subtracted). With DEPTH_CONFIG and the
sequence folder SEQUENCE (its rendered depth), a fourth replay in the manager runs the chain
with the depth stages (egomotion.launch depth:=true) and adds a `depth` section: the published
depth images every 0.5 s from 1 s on against the rendered depth, and the chain's CPU with them.
Last, the DDS link (a `dds` section): the chain with DdsBridgeNodelet and dds_echo, the bridge's
latency, and the native front end egomotion_dds fed the bag by dds_play.
Usage: ros_demo.py BAG BASIS CONFIG SUMMARY_JSON [DEPTH_CONFIG SEQUENCE] (needs a running
master)."""
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time

import numpy as np
import rosbag
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image
from std_msgs.msg import Float64

from dds_helpers import DdsEcho, non_loopback, socket_addresses


# The egomotion nodelet's latency diagnostics (doc/ros_api.md).
LATENCY_MEDIAN = "latency from image arrival, median of last 4096 (ms)"
LATENCY_P99 = "latency from image arrival, 99th percentile of last 4096 (ms)"


def nodelet_processes():
    """PIDs of the nodelet manager and loaders (the chain's processes)."""
    pids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open("/proc/%s/cmdline" % d, "rb") as f:
                    cmd = f.read().split(b"\0")
            except OSError:
                continue
            if any(c.endswith(b"/nodelet") or c == b"nodelet" for c in cmd):
                pids.append(int(d))
    return pids


def cpu_seconds(pids):
    total = 0.0
    for p in pids:
        try:
            with open("/proc/%d/stat" % p) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except OSError:
            pass
    return total


def memory_kib(pids, key):
    total = 0
    for p in pids:
        try:
            with open("/proc/%d/status" % p) as f:
                for line in f:
                    if line.startswith(key + ":"):
                        total += int(line.split()[1])
        except OSError:
            pass
    return total


def stop(chain):
    """Stops a roslaunch of the chain (SIGINT, then SIGKILL after 30 s)."""
    chain.send_signal(2)
    try:
        chain.wait(timeout=30)
    except subprocess.TimeoutExpired:
        chain.kill()
        chain.wait()


def replay_in_manager(bag, pids, twists):
    """The bag played by BagCameraNodelet in the chain's manager: the chain's CPU per second of
    output, less the camera nodelet's own CPU time."""
    cpu_camera = []
    sub = rospy.Subscriber("/bag_camera/cpu_seconds", Float64, lambda m: cpu_camera.append(m.data))
    start = len(twists)
    cpu0 = cpu_seconds(pids)
    loader = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/BagCameraNodelet",
                               "hfr_egomotion_manager", "__name:=bag_camera", "_bag:=" + bag],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while not cpu_camera and time.time() < deadline:
            time.sleep(0.1)
        cpu1 = cpu_seconds(pids)
        time.sleep(0.5)
    finally:
        loader.send_signal(2)  # unloads the camera nodelet
        try:
            loader.wait(timeout=20)
        except subprocess.TimeoutExpired:
            loader.kill()
        sub.unregister()
    got = twists[start:]
    if not cpu_camera or len(got) < 2:
        print("[demo] the in-manager replay did not finish; its figures are left out", flush=True)
        return {}
    span = got[-1][0] - got[0][0]
    return {
        "in_manager_twists": len(got),
        "in_manager_camera_cpu_s": cpu_camera[0],
        "chain_cpu_percent_of_one_core_in_manager": 100.0 * (cpu1 - cpu0 - cpu_camera[0]) / max(1e-9, span),
    }


def level_truth(depth_mm, factor=2):
    """Rendered depth (mm, 0 none) at the depth level: 2x2 blocks of one surface (within 5%), and
    the pixels within 3 px of a depth discontinuity (neighbours more than 10% apart)."""
    z = depth_mm.astype(np.float64) / 1000.0
    h, w = z.shape[0] // factor, z.shape[1] // factor
    b = z[:h * factor, :w * factor].reshape(h, factor, w, factor)
    lo, hi = b.min(axis=(1, 3)), b.max(axis=(1, 3))
    g = np.where((lo > 0) & (hi <= 1.05 * lo), b.mean(axis=(1, 3)), 0.0)
    edge = np.zeros(g.shape, bool)
    for dy, dx in ((0, 1), (1, 0)):
        a, c = g[:g.shape[0] - dy, :g.shape[1] - dx], g[dy:, dx:]
        e = (a > 0) & ((c <= 0) | (np.maximum(a, c) > 1.1 * np.minimum(np.maximum(a, 1e-9), np.maximum(c, 1e-9))))
        e2 = (c > 0) & ((a <= 0) | (np.maximum(a, c) > 1.1 * np.minimum(np.maximum(a, 1e-9), np.maximum(c, 1e-9))))
        edge[:g.shape[0] - dy, :g.shape[1] - dx] |= e
        edge[dy:, dx:] |= e2
    near = np.zeros_like(edge)
    for dy in range(-3, 4):
        for dx in range(-3, 4):
            near |= np.roll(np.roll(edge, dy, 0), dx, 1)
    return g, near


def depth_phase(bag, basis, config, depth_config, sequence):
    """The chain with the depth stages, the bag played in the manager: depth images scored
    against the sequence's rendered depth, the chain's CPU with them."""
    import cv2  # python3-opencv: the 16-bit depth PNGs
    images, diag = {}, {}
    twists = []
    subs = [rospy.Subscriber("/depth/image", Image, lambda m: images.__setitem__(m.header.stamp, m), queue_size=200),
            rospy.Subscriber("/egomotion/twist", TwistStamped, lambda m: twists.append((time.monotonic(), m)),
                             queue_size=2000)]

    def on_diag(msg):
        for st in msg.status:
            diag[st.name] = {kv.key: kv.value for kv in st.values}
    subs.append(rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=50))
    chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch", "config:=" + config,
                              "basis_file:=" + basis, "depth:=true", "depth_config:=" + depth_config],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not any(t == "/depth/image" for t, _ in rospy.get_published_topics()):
            time.sleep(0.2)
        time.sleep(2.0)
        print("[demo] the chain with the depth stages (config %s), the bag played in its manager" % depth_config,
              flush=True)
        cpu = replay_in_manager(bag, nodelet_processes(), twists)
        time.sleep(1.0)
    finally:
        stop(chain)
        for sub in subs:
            sub.unregister()
    with rosbag.Bag(bag) as b:
        stamps = [m.header.stamp for _, m, _ in b.read_messages(topics=["/camera/image_raw"])]
    index = {st: k for k, st in enumerate(stamps)}
    errors, fractions, edges = [], [], []
    t0, due = stamps[0].to_sec(), 1.0
    for st in sorted(images):
        if st.to_sec() - t0 < due or st not in index:
            continue
        due = st.to_sec() - t0 + 0.5
        m = images[st]
        z = np.frombuffer(m.data, np.float32).reshape(m.height, m.width).astype(np.float64)
        gt_mm = cv2.imread(os.path.join(sequence, "depth", "%06d.png" % index[st]), cv2.IMREAD_UNCHANGED)
        g, near = level_truth(gt_mm, gt_mm.shape[1] // m.width)
        valid = g > 0
        ok = valid & np.isfinite(z)
        if not ok.any():
            continue
        rel = np.abs(z[ok] - g[ok]) / g[ok]
        errors.append(float(np.median(rel)))
        fractions.append(float(ok.sum()) / float(valid.sum()))
        e = ok & near
        if e.any():
            edges.append(float(np.median(np.abs(z[e] - g[e]) / g[e])))
    flow = next((v for k, v in diag.items() if k.endswith("translational flow: flow")), {})
    dep = next((v for k, v in diag.items() if k.endswith("depth: map")), {})
    ego = next((v for k, v in diag.items() if k.endswith("egomotion: estimator")), {})
    med = lambda v: float(np.median(v)) if v else float("nan")
    return {
        "depth_images": len(images),
        "depth_images_scored": len(errors),
        "depth_rel_error_median": med(errors),
        "confident_fraction": med(fractions),
        "depth_rel_error_edges_median": med(edges),
        "depth_ms_per_update_median": float(flow.get("ms per update (median)", "nan")) +
        float(dep.get("ms per update (median)", "nan")),
        "chain_cpu_percent_of_one_core_with_depth": cpu.get("chain_cpu_percent_of_one_core_in_manager", float("nan")),
        # The twist's latency while the depth stages share the manager (their updates must not
        # hold the egomotion back).
        "latency_ms_median_with_depth": float(ego.get(LATENCY_MEDIAN, "nan")),
        "latency_ms_p99_with_depth": float(ego.get(LATENCY_P99, "nan")),
    }


def echo_args(domain, topic, count):
    """dds_echo's arguments for `count` samples of `topic`, reliable keep-all."""
    return ["--domain", str(domain), "--topic", topic, "--keep-all", "--count", str(count), "--timeout", "300"]


def rotation_rmse_rel(twists, truth):
    """sqrt(sum (w - w_gt)^2 / sum w_gt^2) over wy, wz; twists as (stamp, wy, wz)."""
    se = st = 0.0
    for stamp, wy, wz in twists:
        t = truth.get(stamp)
        if t is not None:
            se += (wy - t.angular.y) ** 2 + (wz - t.angular.z) ** 2
            st += t.angular.y ** 2 + t.angular.z ** 2
    return math.sqrt(se / max(1e-30, st))


def dds_phase(bag, basis, config, truth):
    """The DDS link: the chain with DdsBridgeNodelet loaded into its manager on a random domain
    and dds_echo (started first) reading every twist; the bridge's latency (dds_bridge_latency);
    and the native front end egomotion_dds fed the bag by dds_play, no ROS in its loop."""
    domain = random.randint(100, 199)
    with rosbag.Bag(bag) as b:
        images = b.get_message_count(topic_filters=["/camera/image_raw"])
    ros_twists = []
    sub = rospy.Subscriber("/egomotion/twist_with_covariance", TwistWithCovarianceStamped, ros_twists.append,
                           queue_size=2000)
    chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch", "config:=" + config,
                              "basis_file:=" + basis], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    bridge = None
    try:
        deadline = time.time() + 60
        while time.time() < deadline and sub.get_num_connections() == 0:
            time.sleep(0.2)
        manager = int(subprocess.check_output(["pgrep", "-f", "__name:=hfr_egomotion_manager"]).split()[0])
        before = socket_addresses(manager)
        echo = DdsEcho(echo_args(domain, "twist", images - 1))
        bridge = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/DdsBridgeNodelet",
                                   "hfr_egomotion_manager", "__name:=dds_bridge", "_domain_id:=%d" % domain,
                                   "_twist_history_depth:=0"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if not echo.matched.wait(60):
            print("[demo] dds_echo did not match the bridge; the dds section is left out", flush=True)
            return None
        added = [v for k, v in socket_addresses(manager).items() if k not in before and
                 (v[0].startswith("udp") or v[2] == "0A")]
        time.sleep(1.0)
        print("[demo] replaying the bag through the chain with the DDS bridge (domain %d)" % domain, flush=True)
        subprocess.run(["rosbag", "play", "-q", "-r", "1", "--wait-for-subscribers", bag], check=True,
                       stdin=subprocess.DEVNULL, timeout=600)
        received = echo.finish()
    finally:
        if bridge is not None:
            bridge.send_signal(2)
            try:
                bridge.wait(timeout=20)
            except subprocess.TimeoutExpired:
                bridge.kill()
        stop(chain)
        sub.unregister()
    with tempfile.NamedTemporaryFile(suffix=".json") as f:
        subprocess.run(["rosrun", "hfr_egomotion", "dds_bridge_latency", "--count", "600", "--json", f.name],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
        latency = json.load(open(f.name))
    # The native front end: the bag as ROS 2 samples, no ROS master in its loop.
    domain2 = domain + 1 if domain < 199 else 100
    odom = DdsEcho(echo_args(domain2, "odom", images - 1))
    twist = DdsEcho(echo_args(domain2, "twist", images - 1))
    estimator = os.path.join(os.path.dirname(config), "estimator_120hz.yaml")
    frontend = subprocess.Popen(["rosrun", "hfr_egomotion", "egomotion_dds", "--basis", basis, "--config", estimator,
                                 "--domain", str(domain2), "--frames", str(images), "--timeout", "20"],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    time.sleep(2.0)
    fe_pid = int(subprocess.check_output(["pgrep", "-n", "-f", "egomotion_dds --basis"]).split()[0])
    fe_sockets = list(socket_addresses(fe_pid).values())
    print("[demo] the native front end egomotion_dds fed the bag by dds_play (domain %d)" % domain2, flush=True)
    subprocess.run(["rosrun", "hfr_egomotion", "dds_play", bag, "--domain", str(domain2), "--wait-readers", "1"],
                   check=True, stdout=subprocess.DEVNULL, timeout=600)
    fe_out, _ = frontend.communicate(timeout=120)
    fe = {k: float(v) for k, v in (kv.split() for kv in fe_out.strip().split(": ", 1)[1].split(", ")
                                   if kv.split()[0] in ("cpu_s", "frame_ms_median"))}
    odoms, fe_twists = odom.finish(), twist.finish()
    stamps = [rospy.Time(t["sec"], t["nanosec"]) for t in fe_twists]
    return {
        "samples_published": len(ros_twists),
        "samples_received": len(received),
        "samples_equal": sum(1 for a, b in zip(ros_twists, received)
                             if (a.header.stamp.secs, a.header.stamp.nsecs) == (b["sec"], b["nanosec"]) and
                             [a.twist.twist.angular.z, a.twist.twist.linear.x] == [b["angular"][2], b["linear"][0]]),
        "latency_ms_median": latency["dds_bridge_latency_ms_median"],
        "latency_ms_p99": latency["dds_bridge_latency_ms_p99"],
        "non_loopback_sockets": len(non_loopback(added)) + len(non_loopback(fe_sockets)),
        "bridge_sockets": len(added),
        "frontend_sockets": len(fe_sockets),
        "frontend_odometry": len(odoms),
        # CPU time per frame of the whole front end process (DDS threads included) over the
        # replay, beside the nodelet chain's (ros.chain_cpu_percent_of_one_core, per frame).
        "frontend_cpu_ms_per_frame": 1000.0 * fe.get("cpu_s", float("nan")) / max(1, len(odoms)),
        "frontend_frame_ms_median": fe.get("frame_ms_median", float("nan")),
        "frontend_rotation_rate_rmse_rel": rotation_rmse_rel(
            [(s, t["angular"][1], t["angular"][2]) for s, t in zip(stamps, fe_twists)], truth),
    }


def main():
    bag, basis, config, summary_path = sys.argv[1:5]
    depth_args = sys.argv[5:7]
    rospy.init_node("hfr_demo_collector", disable_signals=True)
    twists, truth, diag = [], {}, {}
    rospy.Subscriber("/egomotion/twist", TwistStamped, lambda m: twists.append((time.monotonic(), m)),
                     queue_size=2000, tcp_nodelay=True)
    rospy.Subscriber("/ground_truth/odom", Odometry, lambda m: truth.__setitem__(m.header.stamp, m.twist.twist),
                     queue_size=2000)

    def on_diag(msg):
        for s in msg.status:
            diag[s.name] = {kv.key: kv.value for kv in s.values}
    rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=50)

    chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch", "config:=" + config,
                              "basis_file:=" + basis], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not any(t == "/egomotion/twist" for t, _ in rospy.get_published_topics()):
            time.sleep(0.2)
        time.sleep(2.0)
        print("[demo] replaying %s through the nodelet chain at 120 Hz (rosbag play -r 1)" % bag, flush=True)
        pids = nodelet_processes()
        cpu0, wall0, rss0 = cpu_seconds(pids), time.monotonic(), memory_kib(pids, "VmRSS")
        subprocess.run(["rosbag", "play", "-q", "-r", "1", "--wait-for-subscribers", bag], check=True,
                       stdin=subprocess.DEVNULL, timeout=600)
        # CPU over the replay itself, as a share of one core; memory of the chain's processes.
        cpu1, wall1, rss1 = cpu_seconds(pids), time.monotonic(), memory_kib(pids, "VmRSS")
        time.sleep(2.5)  # last messages and one more diagnostics period
        first = len(twists)
        diag_first = {k: dict(v) for k, v in diag.items()}
        # A second replay: the chain's memory after it must equal the memory after the first
        # (no growth over time); the accuracy and rates below come from the first replay.
        subprocess.run(["rosbag", "play", "-q", "-r", "1", bag], check=True, stdin=subprocess.DEVNULL, timeout=600)
        time.sleep(1.0)
        rss2 = memory_kib(pids, "VmRSS")
        peak = memory_kib(pids, "VmHWM")
        in_manager = replay_in_manager(bag, pids, twists)
    finally:
        stop(chain)

    del twists[first:]
    grad = next((v for k, v in diag_first.items() if k.endswith("gradients: frames")), {})
    ego = next((v for k, v in diag_first.items() if k.endswith("egomotion: estimator")), {})
    with rosbag.Bag(bag) as b:
        images = b.get_message_count(topic_filters=["/camera/image_raw"])
    n = len(twists)
    span = twists[-1][0] - twists[0][0] if n > 1 else 0.0
    if not span > 0.0:
        # Nothing to divide by: the rates, errors and CPU share below are NaN, not a number made up.
        print("[demo] the chain published %d twists for %d images; its figures are NaN" % (n, images), flush=True)
    # Accuracy on the estimated axes, matched to ground truth by stamp.
    se = {"vx": 0.0, "wy": 0.0, "wz": 0.0}
    st = dict(se)
    for _, m in twists:
        t = truth.get(m.header.stamp)
        if t is None:
            continue
        for k, e, g in (("vx", m.twist.linear.x, t.linear.x), ("wy", m.twist.angular.y, t.angular.y),
                        ("wz", m.twist.angular.z, t.angular.z)):
            se[k] += (e - g) ** 2
            st[k] += g ** 2
    ros = {
        "images": images,
        "images_received": int(grad.get("received", "-1")),
        "twists": n,
        "frames_dropped": images - 1 - n,
        "output_rate_hz": (n - 1) / span if span > 0 else 0.0,
        "latency_ms_median": float(ego.get(LATENCY_MEDIAN, "nan")),
        "latency_ms_p99": float(ego.get(LATENCY_P99, "nan")),
        "egomotion_processing_ms_last": float(ego.get("processing time (ms)", "nan")),
        "rotation_rate_rmse_rel": math.sqrt((se["wy"] + se["wz"]) / (st["wy"] + st["wz"]))
        if st["wy"] + st["wz"] > 0 else float("nan"),
        "forward_velocity_rmse_rel": math.sqrt(se["vx"] / st["vx"]) if st["vx"] > 0 else float("nan"),
        # CPU time of the chain's processes during the replay, per second of 120 Hz output (the
        # span from the first to the last twist; the replay's wall time is a little longer).
        "chain_cpu_percent_of_one_core": 100.0 * (cpu1 - cpu0) / span if span > 0.0 else float("nan"),
        "replay_wall_s": wall1 - wall0,
        "chain_rss_mib_start": rss0 / 1024.0,
        "chain_rss_mib_after_replay": rss1 / 1024.0,
        "chain_rss_mib_after_second_replay": rss2 / 1024.0,
        "chain_peak_rss_mib": peak / 1024.0,
    }
    ros.update(in_manager)
    depth = depth_phase(bag, basis, config, depth_args[0], depth_args[1]) if len(depth_args) == 2 else None
    dds = dds_phase(bag, basis, config, truth)
    if dds is not None:
        dds["chain_cpu_ms_per_frame"] = ros["chain_cpu_percent_of_one_core"] / 100.0 * span / max(1, n) * 1000.0
    with open(summary_path) as f:
        summary = json.load(f)
    summary["ros"] = ros
    if depth is not None:
        summary["depth"] = depth
    if dds is not None:
        summary["dds"] = dds
    with open(summary_path, "w") as f:
        json.dump(summary, f, indent=2)
    for k, v in ros.items():
        print("  ros.%s: %s" % (k, round(v, 4) if isinstance(v, float) else v))
    for k, v in (depth or {}).items():
        print("  depth.%s: %s" % (k, round(v, 4) if isinstance(v, float) else v))
    for k, v in (dds or {}).items():
        print("  dds.%s: %s" % (k, round(v, 4) if isinstance(v, float) else v))


if __name__ == "__main__":
    main()
