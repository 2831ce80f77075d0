#!/usr/bin/env python3
"""Every shipped config file against the package's parameter table (parameter_table's JSON):
each key known to the nodelet (or the estimator file) it is for, each value of the table's type
and in its range. ROS parameter files are read as rosparam reads them (YAML 1.1: `1.0e6` is a
string there, `1.0e+6` a number). Writes one JUnit case per file.
Usage: check_configs.py PARAMETER_TABLE_BINARY CONFIG_DIR RESULT_XML"""
import json
import math
import os
import subprocess
import sys
from xml.sax.saxutils import escape

import yaml


def problems_of(section, table, numeric_bools):
    out = []
    for key, value in section.items():
        spec = table.get(key)
        if spec is None:
            out.append("unknown parameter '%s'" % key)
            continue
        t = spec["type"]
        if t == "bool":
            ok = isinstance(value, bool) or (numeric_bools and value in (0, 1) and not isinstance(value, float))
        elif t == "int":
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif t == "double":
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        elif t == "double[]":
            ok = isinstance(value, list) and all(isinstance(v, (int, float)) for v in value)
        else:
            ok = isinstance(value, str)
        if not ok:
            out.append("%s: %r is not of type %s" % (key, value, t))
            continue
        if t in ("int", "double"):
            lo, hi = spec.get("min", -math.inf), spec.get("max", math.inf)
            below = value <= lo if spec["min_open"] else value < lo
            above = value >= hi if spec["max_open"] else value > hi
            if below or above or not math.isfinite(value):
                out.append("%s: %r is outside %s" % (key, value, spec["range"]))
        if t == "string" and "choices" in spec and value not in spec["choices"]:
            out.append("%s: %r is not %s" % (key, value, spec["range"]))
    return out


def main():
    binary, config_dir, result = sys.argv[1:4]
    tables = json.loads(subprocess.check_output([binary]))
    cases = []
    for name in sorted(os.listdir(config_dir)):
        if not name.endswith(".yaml"):
            continue
        path = os.path.join(config_dir, name)
        text = open(path).read()
        problems = []
        if text.startswith("%YAML:1.0"):  # an estimator file, read by OpenCV's FileStorage
            data = yaml.safe_load(text.split("\n", 1)[1])
            problems = problems_of(data, tables["estimator_file"], numeric_bools=True)
        else:  # a ROS parameter file: one section per nodelet of launch/egomotion.launch
            data = yaml.safe_load(text)
            for section, values in data.items():
                if section not in ("gradients", "egomotion"):
                    problems.append("unknown section '%s'" % section)
                    continue
                problems += ["%s/%s" % (section, p) for p in problems_of(values, tables[section], False)]
        for p in problems:
            print("%s: %s" % (name, p))
        cases.append((name, problems))
    if not cases:
        print("no config files in " + config_dir)
        cases.append(("none", ["no config files"]))
    failures = sum(1 for _, p in cases if p)
    os.makedirs(os.path.dirname(result), exist_ok=True)
    with open(result, "w") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="config_files" tests="%d" failures="%d" '
                'errors="0">' % (len(cases), failures))
        for name, problems in cases:
            f.write('<testcase classname="config_files" name="%s">' % escape(name))
            if problems:
                f.write('<failure message="%s"/>' % escape("; ".join(problems), {'"': "&quot;"}))
            f.write("</testcase>")
        f.write("</testsuite>\n")
    print("%d config files checked against the parameter table, %d with problems" % (len(cases), failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
