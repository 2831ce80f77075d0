#!/usr/bin/env python3
"""rostest: a parameter of the wrong type or out of range is refused by name (a FATAL message
naming it), never replaced by its default silently. Each case starts an egomotion node with one
bad private parameter (`_name:=value` on its command line, typed as roscpp types it: an integer,
a real, true/false, else a string) and reads its output until the message comes. (A YAML 1.1
file reads `1.0e6` as a string: test/check_configs.py checks the shipped files for that.)"""
import os
import select
import subprocess
import time
import unittest

import roslib.packages
import rospy
import rostest

CASES = [
    ("sigma_intensity", "abc", "~sigma_intensity must be a number"),
    ("grid_cols", "33.5", "~grid_cols must be an integer"),
    ("loss", "3", "~loss must be a string"),
    ("threads", "two", "~threads must be an integer"),
    ("assumed_depth", "'2.0'", "~assumed_depth must be a number"),
    ("assumed_depth", "-1.0", "~assumed_depth = -1 is outside (0, inf)"),
    ("merge_factor", "2.0", "~merge_factor = 2 is outside [0, 1)"),
    ("accumulation", "sums", "~accumulation = 'sums' is not one of moments, direct"),
]


def output_of(args, wanted, timeout):
    """Runs the node until a line contains `wanted` or `timeout` s pass; returns its output."""
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    text = b""
    deadline = time.time() + timeout
    try:
        while time.time() < deadline and wanted.encode() not in text:
            ready, _, _ = select.select([p.stdout], [], [], 0.2)
            if ready:
                chunk = os.read(p.stdout.fileno(), 4096)
                if not chunk:
                    break
                text += chunk
    finally:
        p.terminate()
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    return text.decode(errors="replace")


class BadParams(unittest.TestCase):
    def test_each_bad_parameter_is_refused_by_name(self):
        node = roslib.packages.find_node("hfr_egomotion", "egomotion_node")
        self.assertTrue(node, "egomotion_node not found")
        for k, (name, value, wanted) in enumerate(CASES):
            out = output_of([node[0], "__name:=bad_params_%d" % k, "_%s:=%s" % (name, value)], wanted, 20)
            self.assertIn(wanted, out, "%s:=%s gave: %s" % (name, value, out[-600:]))
            self.assertIn("EgomotionNodelet not started", out)
        # The control: a good value starts the node (no FATAL within its first seconds).
        out = output_of([node[0], "__name:=bad_params_good", "_assumed_depth:=2.5"], "FATAL", 3)
        self.assertNotIn("FATAL", out, out[-600:])


if __name__ == "__main__":
    rospy.init_node("test_bad_params")
    rostest.rosrun("hfr_egomotion", "bad_params", BadParams)
