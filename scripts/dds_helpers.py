#!/usr/bin/env python3
"""Helpers of the DDS link's checks (scripts/ros_demo.py, test/test_dds_bridge.py,
test/dds_frontend.sh): the UDP and TCP sockets of a process with their local addresses (its
socket inodes from /proc/PID/fd looked up in /proc/PID/net/{udp,udp6,tcp,tcp6}), and dds_echo
run in the background.
Usage: dds_helpers.py PID   prints the sockets; exits 1 when one is bound elsewhere than
                             127.0.0.1 or ::1, or when there is none."""
import json
import os
import subprocess
import sys
import threading
import time

LOOPBACK = ("0100007F", "00000000000000000000000001000000")  # 127.0.0.1 and ::1 as /proc writes them


def socket_addresses(pid):
    """{inode: (proto, local address hex, state hex)} of the process's UDP and TCP sockets."""
    inodes = set()
    for f in os.listdir("/proc/%d/fd" % pid):
        try:
            link = os.readlink("/proc/%d/fd/%s" % (pid, f))
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    out = {}
    for proto in ("udp", "udp6", "tcp", "tcp6"):
        with open("/proc/%d/net/%s" % (pid, proto)) as f:
            for line in list(f)[1:]:
                p = line.split()
                if p[9] in inodes:
                    out[p[9]] = (proto, p[1].split(":")[0], p[3])
    return out


def non_loopback(sockets):
    """Those of `sockets` (socket_addresses' values) bound to anything but 127.0.0.1 or ::1."""
    return [s for s in sockets if s[1] not in LOOPBACK]


class DdsEcho:
    """`rosrun hfr_egomotion dds_echo ARGS` in the background: its JSON lines, and whether its
    reader has matched a writer."""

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

    def finish(self, timeout=60):
        """Waits for it to end (killed after `timeout` s); its lines."""
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        time.sleep(0.2)
        return self.lines


if __name__ == "__main__":
    found = list(socket_addresses(int(sys.argv[1])).values())
    print("sockets:", sorted(found))
    bad = non_loopback(found)
    if bad or not found:
        print("not on loopback:" if bad else "no socket found", bad)
        sys.exit(1)
