#!/usr/bin/env python3
"""The soak's ROS side (scripts/soak sets up a private master and renders the bag): starts
egomotion.launch, loads BagCameraNodelet into its manager with ~loop_seconds, samples the
manager's resident memory after the warm-up and at the end, and reads the counts from the
nodelets' diagnostics. Usage: soak.py BAG MINUTES RATE CONFIG"""
import os
import subprocess
import sys
import time
import xmlrpc.client

import rosgraph
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import UInt64

from ros_demo import memory_kib, stop  # the demo's: a process's VmRSS, a roslaunch stopped

MANAGER = "/hfr_egomotion_manager"


def main():
    bag, minutes, rate, config = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
    seconds = 60.0 * minutes
    warmup = min(10.0, 0.2 * seconds)
    rospy.init_node("soak", anonymous=True, disable_signals=True)
    diag, published = {}, []

    def on_diag(msg):
        for s in msg.status:
            diag[s.name] = {kv.key: kv.value for kv in s.values}
    rospy.Subscriber("/diagnostics", DiagnosticArray, on_diag, queue_size=50)
    chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch", "config:=" + config],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    loader = None
    try:
        deadline = time.time() + 60
        while time.time() < deadline and "egomotion: estimator" not in diag:
            time.sleep(0.2)
        if "egomotion: estimator" not in diag:
            sys.exit("soak: the chain did not start")
        pid = xmlrpc.client.ServerProxy(rosgraph.Master("/soak").lookupNode(MANAGER)).getPid("/soak")[2]
        rospy.Subscriber("/soak_camera/published", UInt64, lambda m: published.append(m.data))
        loader = subprocess.Popen(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/BagCameraNodelet",
                                   MANAGER, "__name:=soak_camera", "_bag:=" + bag, "_loop_seconds:=%f" % seconds],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        print("[soak] %.1f min at %g Hz (%s), warm-up %.0f s" % (minutes, rate, os.path.basename(bag), warmup),
              flush=True)
        deadline = time.time() + 60
        while time.time() < deadline and int(diag.get("egomotion: estimator", {}).get("estimates", "0")) == 0:
            time.sleep(0.05)
        start = time.time()
        time.sleep(warmup)
        rss_start = memory_kib([pid], "VmRSS")
        deadline = start + seconds + 60
        while time.time() < deadline and not published:
            time.sleep(0.2)
        if not published:
            sys.exit("soak: the camera did not finish")
        time.sleep(1.5)  # the last frames and a diagnostics period
        rss_end = memory_kib([pid], "VmRSS")
        ego, grad = diag["egomotion: estimator"], diag["gradients: frames"]
        frames = int(ego["estimates"])
        dropped = published[0] - 1 - frames
        reasons = {"%s %s" % (who, k[len("dropped: "):]): int(v) for who, d in (("gradients", grad), ("egomotion", ego))
                   for k, v in d.items() if k.startswith("dropped: ") and int(v) > 0}
        print("[soak] camera published %d images; gradients received %s; estimated %d (%.1f Hz); package drops: %s"
              % (published[0], grad.get("received", "?"), frames, frames / seconds,
                 ", ".join("%s %d" % r for r in reasons.items()) or "none"), flush=True)
        print("soak: frames=%d dropped=%d rss_start_kb=%d rss_end_kb=%d" % (frames, dropped, rss_start, rss_end),
              flush=True)
    finally:
        if loader is not None:
            stop(loader)
        stop(chain)


if __name__ == "__main__":
    main()
