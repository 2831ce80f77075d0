#!/usr/bin/env python3
"""rostest: a parameter of the wrong type or out of range is refused by name (a FATAL message
naming it), never replaced by its default silently, and the node exits 1 (in a manager, the
load fails and the manager lives). Each case starts an egomotion node with one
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
# What no single entry refuses: the ground-plane start's far depth below its known range.
PAIRS = [
    (["_translation_model:=ground_plane", "_far_depth:=5.0"], "far_depth (5 m) must be at least max_range (10 m)"),
]


def output_of(args, wanted, timeout, until_exit=False):
    """Runs the node until a line contains `wanted` (with `until_exit`, until it exits) or
    `timeout` s pass; returns its output and its exit code (None: it was still running)."""
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    text = b""
    deadline = time.time() + timeout
    code = None
    try:
        while time.time() < deadline and (until_exit or wanted.encode() not in text):
            ready, _, _ = select.select([p.stdout], [], [], 0.2)
            if ready:
                chunk = os.read(p.stdout.fileno(), 4096)
                if not chunk:
                    break
                text += chunk
        if until_exit:
            try:
                code = p.wait(timeout=max(0.1, deadline - time.time()))
            except subprocess.TimeoutExpired:
                code = None
    finally:
        if p.poll() is None:
            p.terminate()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
    return text.decode(errors="replace"), code


class BadParams(unittest.TestCase):
    def test_each_bad_parameter_is_refused_by_name(self):
        node = roslib.packages.find_node("hfr_egomotion", "egomotion_node")
        self.assertTrue(node, "egomotion_node not found")
        cases = [(["_%s:=%s" % (name, value)], wanted) for name, value, wanted in CASES] + PAIRS
        for k, (args, wanted) in enumerate(cases):
            # The node says which parameter, and exits 1: a supervisor sees it failed.
            out, code = output_of([node[0], "__name:=bad_params_%d" % k] + args, wanted, 20, until_exit=True)
            self.assertIn(wanted, out, "%s gave: %s" % (" ".join(args), out[-600:]))
            self.assertIn("EgomotionNodelet not started", out)
            self.assertEqual(code, 1, "%s: the node did not exit 1 (%s): %s" % (" ".join(args), code, out[-600:]))
        # The control: a good value starts the node (no FATAL within its first seconds, still running).
        out, _ = output_of([node[0], "__name:=bad_params_good", "_assumed_depth:=2.5"], "FATAL", 3)
        self.assertNotIn("FATAL", out, out[-600:])

    def test_a_bad_parameter_fails_the_load_and_the_manager_lives(self):
        # In a manager: `nodelet load` with a bad parameter exits non-zero (roslaunch's required
        # and respawn act on it), the manager keeps running, and a good load after it works.
        # HFR_MANAGER_PREFIX as egomotion.launch honours it (scripts/test --sanitize).
        prefix = os.environ.get("HFR_MANAGER_PREFIX", "").split()
        manager = subprocess.Popen(prefix + ["rosrun", "nodelet", "nodelet", "manager", "__name:=bad_params_manager"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(2.0)
            out, code = output_of(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/EgomotionNodelet",
                                   "bad_params_manager", "__name:=bad_params_loaded", "_grid_cols:=1"], "", 30,
                                  until_exit=True)
            self.assertNotEqual(code, None, "nodelet load did not exit: " + out[-600:])
            self.assertNotEqual(code, 0, "nodelet load exited 0 with a bad parameter: " + out[-600:])
            self.assertIsNone(manager.poll(), "the manager died")
            out, code = output_of(["rosrun", "nodelet", "nodelet", "load", "hfr_egomotion/EgomotionNodelet",
                                   "bad_params_manager", "__name:=good_params_loaded"], "FATAL", 4)
            self.assertNotIn("FATAL", out, out[-600:])
            self.assertIsNone(code)  # still loaded, running
            self.assertIsNone(manager.poll(), "the manager died")
        finally:
            manager.terminate()
            manager.wait(timeout=10)


if __name__ == "__main__":
    rospy.init_node("test_bad_params")
    rostest.rosrun("hfr_egomotion", "bad_params", BadParams)
