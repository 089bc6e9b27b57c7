#!/usr/bin/python3
"""Refuses a roslaunch argument that the launch file does not declare.

roslaunch ignores `name:=value` for a name that the top-level file has no <arg> for (a
misspelt `layer:=3` runs the default job). Usage:

    check_launch_args.py LAUNCH_FILE [ARG ...]

Exit status 0 when every `name:=value` names an <arg> of LAUNCH_FILE (options such as
--screen pass unchecked); 2, with the known names, otherwise; 1 when the file is unreadable.
Only the top-level file counts: roslaunch hands command-line arguments to it alone, and it
passes them on to the files it includes.
"""
import sys
import xml.etree.ElementTree as ET


def declared_args(path):
    """Names of the top-level <arg> elements of a launch file, in file order."""
    root = ET.parse(path).getroot()
    return [a.get("name") for a in root.findall("arg") if a.get("name")]


def unknown_args(argv, known):
    """The `name:=value` arguments of argv whose name is not in known."""
    bad = []
    for a in argv:
        if ":=" in a and not a.startswith("-"):
            name = a.split(":=", 1)[0]
            if name not in known:
                bad.append(name)
    return bad


def main(argv):
    if len(argv) < 2:
        sys.stderr.write(__doc__)
        return 1
    path = argv[1]
    try:
        known = declared_args(path)
    except (OSError, ET.ParseError) as e:
        sys.stderr.write("%s: cannot read the launch file: %s\n" % (path, e))
        return 1
    bad = unknown_args(argv[2:], known)
    if bad:
        sys.stderr.write("%s: unknown argument%s %s; the known arguments are: %s\n"
                         % (path, "s" if len(bad) > 1 else "", ", ".join(bad), ", ".join(known)))
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
