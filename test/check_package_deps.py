#!/usr/bin/python3
"""check_package_deps.py [PACKAGE_XML]: package.xml declares everything the package uses, so
rosdep can install it. Checked against the sources (default: the checkout's package.xml):
  - every pkg= of launch/*.launch and test/*.test (roslaunch starts that package's node);
  - every top-level Python import of test/*.py, scripts/*.py and the Python scripts of scripts/
    (the standard library, the package's own modules and the generated message packages of
    msg_packages/ aside; yaml, matplotlib and numpy map to their rosdep keys python3-yaml,
    python3-matplotlib and python3-numpy);
  - every message package msg/*.msg and msg_packages/*/{msg,srv}/* refer to;
  - every message package the Rust nodes and tools use (rosrust_msg::<package>:: in nodes/,
    src/).
Exit 0 when all are declared (any of depend, build_depend, exec_depend, test_depend,
buildtool_depend), 1 listing each missing one and where it is used, 2 for a package.xml that
cannot be read. tests/ros_package.rs runs it, also on a package.xml with a dependency removed.
"""
import ast
import glob
import os
import re
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEP_TAGS = ("depend", "build_depend", "exec_depend", "run_depend", "test_depend", "buildtool_depend",
            "build_export_depend")
# Python modules whose rosdep key is not the module's name.
PY_KEYS = {"yaml": "python3-yaml", "matplotlib": "python3-matplotlib", "numpy": "python3-numpy"}


def declared(package_xml):
    root = ET.parse(package_xml).getroot()
    return {e.text.strip() for tag in DEP_TAGS for e in root.iter(tag) if e.text}, root.findtext("name")


def python_files():
    files = glob.glob(os.path.join(ROOT, "test", "*.py")) + glob.glob(os.path.join(ROOT, "scripts", "*.py"))
    for f in glob.glob(os.path.join(ROOT, "scripts", "*")):
        if os.path.isfile(f) and not f.endswith(".py"):
            with open(f, errors="replace") as fh:
                if "python" in fh.readline():
                    files.append(f)
    return sorted(files)


def imports(path):
    with open(path) as fh:
        tree = ast.parse(fh.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def uses(self_name):
    """{dependency: [where it is used]}"""
    found = {}

    def add(dep, where):
        found.setdefault(dep, []).append(os.path.relpath(where, ROOT))

    for f in sorted(glob.glob(os.path.join(ROOT, "launch", "*.launch")) + glob.glob(os.path.join(ROOT, "test", "*.test"))):
        with open(f) as fh:
            for pkg in re.findall(r'\bpkg="([^"$]+)"', fh.read()):
                add(pkg, f)
    vendored = {os.path.basename(p) for p in glob.glob(os.path.join(ROOT, "msg_packages", "*"))}
    local = {os.path.splitext(os.path.basename(f))[0] for f in python_files()}
    for f in python_files():
        for mod in imports(f):
            if mod in sys.stdlib_module_names or mod in local or mod in vendored:
                continue
            add(PY_KEYS.get(mod, mod), f)
    defs = glob.glob(os.path.join(ROOT, "msg", "*.msg")) + glob.glob(os.path.join(ROOT, "msg_packages", "*", "*", "*.*"))
    for f in sorted(defs):
        with open(f) as fh:
            for line in fh:
                m = re.match(r"\s*([A-Za-z_][A-Za-z0-9_]*)/[A-Za-z_][A-Za-z0-9_]*(\[\d*\])?\s+\w", line)
                if m and m.group(1) not in vendored:
                    add(m.group(1), f)
    for f in sorted(glob.glob(os.path.join(ROOT, "nodes", "**", "*.rs"), recursive=True)
                    + glob.glob(os.path.join(ROOT, "src", "**", "*.rs"), recursive=True)):
        with open(f) as fh:
            for pkg in set(re.findall(r"rosrust_msg::([a-z_][a-z0-9_]*)::", fh.read())):
                if pkg not in vendored:
                    add(pkg, f)
    found.pop(self_name, None)
    return found


def main(argv):
    package_xml = argv[0] if argv else os.path.join(ROOT, "package.xml")
    try:
        deps, name = declared(package_xml)
    except (OSError, ET.ParseError) as e:
        print("check_package_deps: %s: %s" % (package_xml, e), file=sys.stderr)
        return 2
    used = uses(name)
    missing = {d: w for d, w in used.items() if d not in deps}
    if missing:
        print("check_package_deps: %s does not declare:" % package_xml, file=sys.stderr)
        for d in sorted(missing):
            where = sorted(set(missing[d]))
            print("  %s (used by %s%s)" % (d, ", ".join(where[:3]), ", ..." if len(where) > 3 else ""), file=sys.stderr)
        return 1
    print("check_package_deps: %s declares all %d packages used: %s" % (package_xml, len(used), ", ".join(sorted(used))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
