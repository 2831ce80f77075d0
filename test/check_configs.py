#!/usr/bin/env python3
"""Every shipped config file against the package's parameter table (parameter_table's JSON):
each key known to the nodelet (or the estimator file) it is for, each value of the table's type
and in its range, and each key's line commented with the table's unit, range and meaning. ROS
parameter files are read as rosparam reads them (YAML 1.1: `1.0e6` is a string there, `1.0e+6`
a number). Writes one JUnit case per file.
Usage: check_configs.py PARAMETER_TABLE_BINARY CONFIG_DIR RESULT_XML
       check_configs.py PARAMETER_TABLE_BINARY CONFIG_DIR --write   (rewrites those comments)"""
import json
import math
import os
import re
import subprocess
import sys
from xml.sax.saxutils import escape

import yaml

KEY_LINE = re.compile(r"^(?P<indent>\s*)(?P<key>[a-z_][a-z0-9_]*):(?P<value>[^#]*?)(?P<space>\s*)(?P<comment>#.*)?$")


def expected_comment(spec):
    """The comment a key's line carries: the table's unit, range and meaning."""
    head = "; ".join(p for p in (spec["unit"], spec["range"]) if p)
    return "# " + (head + ": " if head else "") + spec["description"]


def comments(text, tables_of_section, write, above=False):
    """Problems with the key lines' comments (or, with `write`, the text with them rewritten).
    The comment ends the key's line; with `above` (OpenCV's YAML reader, which takes an inline
    comment for part of a string value) it is the line above the key."""
    out, problems = [], []
    section = None
    for line in text.split("\n"):
        m = KEY_LINE.match(line)
        if m and not m.group("indent") and m.group("value").strip() == "":
            section = m.group("key")  # a ROS file's nodelet section
            out.append(line)
            continue
        table = tables_of_section(section if (m and m.group("indent")) else None)
        spec = table.get(m.group("key")) if (m and table is not None) else None
        if spec is None:
            out.append(line)
            continue
        want = expected_comment(spec)
        if above:
            have = out[-1] if out else ""
            if have != want:
                problems.append("the line above %s is not the table's comment: want '%s'" % (m.group("key"), want))
                out.append(want)
            out.append(line)
            continue
        if (m.group("comment") or "") != want:
            problems.append("the comment of %s is not the table's: want '%s'" % (m.group("key"), want))
        out.append("%s%s:%s  %s" % (m.group("indent"), m.group("key"), m.group("value").rstrip(), want))
    return ("\n".join(out) if write else None), problems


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
    write = result == "--write"
    tables = json.loads(subprocess.check_output([binary]))
    cases = []
    for name in sorted(os.listdir(config_dir)):
        if not name.endswith(".yaml"):
            continue
        path = os.path.join(config_dir, name)
        text = open(path).read()
        problems = []
        if text.startswith("%YAML:1.0"):  # an estimator or depth file, read by OpenCV's FileStorage
            table = tables["depth_file" if name.startswith("depth") else
                           "frontend_file" if name.startswith("egomotion_dds") else "estimator_file"]
            data = yaml.safe_load(text.split("\n", 1)[1])
            problems = problems_of(data, table, numeric_bools=True)
            new_text, bad = comments(text, lambda section: table, write, above=True)
        else:  # a ROS parameter file: one section per nodelet of launch/egomotion.launch
            data = yaml.safe_load(text)
            for section, values in data.items():
                if section not in ("gradients", "egomotion"):
                    problems.append("unknown section '%s'" % section)
                    continue
                problems += ["%s/%s" % (section, p) for p in problems_of(values, tables[section], False)]
            new_text, bad = comments(text, lambda section: tables.get(section), write)
        problems += bad
        if write:
            open(path, "w").write(new_text)
            print("%s: comments written" % name)
            continue
        for p in problems:
            print("%s: %s" % (name, p))
        cases.append((name, problems))
    if write:
        return 0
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
