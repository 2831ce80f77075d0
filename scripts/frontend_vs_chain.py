#!/usr/bin/env python3
"""Part of scripts/benchmark: the time per frame of the native DDS front end (egomotion_dds, fed
a rendered 512x512 120 Hz bag by dds_play) beside the nodelet chain's (egomotion.launch, the
same bag played by rosbag play at 120 Hz), both with the same learned-free analytic basis and
config/estimator_120hz.yaml's estimator: each process's CPU time per frame, and the front end's
own median time per frame (conversion, pyramid, estimate and writes). Needs a running master.
Usage: frontend_vs_chain.py REPO_ROOT FRAMES [JSON]"""
import json
import os
import random
import subprocess
import sys
import tempfile
import time


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main():
    root, frames = sys.argv[1], int(sys.argv[2])
    tool = ["rosrun", "hfr_egomotion"]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(tool + ["render_sequence", "--out", tmp + "/seq", "--frames", str(frames), "--seed", "5",
                               "--no-depth", "--bag", tmp + "/seq.bag"], check=True, **quiet)
        subprocess.run(tool + ["make_basis", tmp + "/seq", "--dof", "pioneer", "--out", tmp + "/basis.json"],
                       check=True, **quiet)
        estimator = os.path.join(root, "config", "estimator_120hz.yaml")
        # The nodelet chain: the manager's CPU over the replay.
        chain = subprocess.Popen(["roslaunch", "hfr_egomotion", "egomotion.launch",
                                  "config:=" + os.path.join(root, "config", "pioneer.yaml"),
                                  "basis_file:=" + tmp + "/basis.json"], start_new_session=True, **quiet)
        try:
            manager = None
            deadline = time.time() + 60
            while manager is None and time.time() < deadline:
                time.sleep(0.5)
                out = subprocess.run(["pgrep", "-f", "__name:=hfr_egomotion_manager"], capture_output=True, text=True)
                manager = int(out.stdout.split()[0]) if out.stdout.strip() else None
            time.sleep(3.0)
            c0 = cpu_seconds(manager)
            subprocess.run(["rosbag", "play", "-q", "-r", "1", tmp + "/seq.bag"], check=True, stdin=subprocess.DEVNULL,
                           **quiet)
            time.sleep(0.5)
            chain_ms = 1000.0 * (cpu_seconds(manager) - c0) / (frames - 1)
        finally:
            os.killpg(chain.pid, 2)
            chain.wait(timeout=30)
        # The front end: its own CPU time and time per frame.
        domain = random.randint(100, 199)
        fe = subprocess.Popen(tool + ["egomotion_dds", "--basis", tmp + "/basis.json", "--config", estimator,
                                      "--domain", str(domain), "--frames", str(frames), "--timeout", "20"],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        time.sleep(1.0)
        subprocess.run(tool + ["dds_play", tmp + "/seq.bag", "--domain", str(domain)], check=True, **quiet)
        out, _ = fe.communicate(timeout=120)
        summary = dict(kv.split() for kv in out.strip().split(": ", 1)[1].split(", ") if len(kv.split()) == 2)
        estimated = int(out.split("estimated ")[1].split(",")[0])
        fe_cpu_ms = 1000.0 * float(summary["cpu_s"]) / max(1, estimated)
        fe_ms = float(summary["frame_ms_median"])
    print("per frame at 120 Hz, 512x512 (%d frames): native DDS front end %.3f ms CPU (its own median %.3f ms per "
          "frame), nodelet chain %.3f ms CPU" % (frames, fe_cpu_ms, fe_ms, chain_ms))
    if len(sys.argv) > 3:
        with open(sys.argv[3], "w") as f:
            json.dump({"frontend_cpu_ms_per_frame": fe_cpu_ms, "frontend_frame_ms_median": fe_ms,
                       "chain_cpu_ms_per_frame": chain_ms}, f)


if __name__ == "__main__":
    main()
