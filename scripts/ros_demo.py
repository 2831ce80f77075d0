#!/usr/bin/env python3
"""The ROS part of scripts/demo: replays a rendered 120 Hz bag through the nodelet chain with
`rosbag play -r 1 --wait-for-subscribers` (wall time, no sim time) and adds a `ros` section to
the demo's JSON summary, measured from inside the process (the nodelets' diagnostics) and from
the published topics, with the CPU time and memory of the chain's processes (/proc) during the
replay; a second replay checks that the memory does not grow. A third replay loads the bag as a
camera into the chain's own manager (hfr_egomotion/BagCameraNodelet), as a camera driver
nodelet would be: the chain's CPU use without the TCP transport from another process (the
camera nodelet's own CPU time, reading the bag, is subtracted). Usage: ros_demo.py BAG BASIS
CONFIG SUMMARY_JSON (needs a running master)."""
import json
import math
import os
import subprocess
import sys
import time

import rosbag
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64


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


def main():
    bag, basis, config, summary_path = sys.argv[1:5]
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
        chain.send_signal(2)
        try:
            chain.wait(timeout=30)
        except subprocess.TimeoutExpired:
            chain.kill()
            chain.wait()

    del twists[first:]
    grad = next((v for k, v in diag_first.items() if k.endswith("gradients")), {})
    ego = next((v for k, v in diag_first.items() if k.endswith("egomotion")), {})
    with rosbag.Bag(bag) as b:
        images = b.get_message_count(topic_filters=["/camera/image_raw"])
    n = len(twists)
    span = twists[-1][0] - twists[0][0] if n > 1 else 0.0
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
        "latency_ms_median": float(ego.get("latency from image arrival, median of last 4096 (ms)", "nan")),
        "egomotion_processing_ms_last": float(ego.get("processing time (ms)", "nan")),
        "rotation_rate_rmse_rel": math.sqrt((se["wy"] + se["wz"]) / max(1e-30, st["wy"] + st["wz"])),
        "forward_velocity_rmse_rel": math.sqrt(se["vx"] / max(1e-30, st["vx"])),
        # CPU time of the chain's processes during the replay, per second of 120 Hz output (the
        # span from the first to the last twist; the replay's wall time is a little longer).
        "chain_cpu_percent_of_one_core": 100.0 * (cpu1 - cpu0) / max(1e-9, span),
        "replay_wall_s": wall1 - wall0,
        "chain_rss_mib_start": rss0 / 1024.0,
        "chain_rss_mib_after_replay": rss1 / 1024.0,
        "chain_rss_mib_after_second_replay": rss2 / 1024.0,
        "chain_peak_rss_mib": peak / 1024.0,
    }
    ros.update(in_manager)
    with open(summary_path) as f:
        summary = json.load(f)
    summary["ros"] = ros
    with open(summary_path, "w") as f:
        json.dump(summary, f, indent=2)
    for k, v in ros.items():
        print("  ros.%s: %s" % (k, round(v, 4) if isinstance(v, float) else v))


if __name__ == "__main__":
    main()
