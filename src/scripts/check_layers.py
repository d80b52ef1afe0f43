#!/usr/bin/python3
"""The layer test: every #include of the C++ tree against the layer table in docs/architecture.md.

The table (the source of truth) lists the packages top to bottom and, inside each package, its layers top to
bottom: the layer's kind (ros, program, testing, library), its folders (relative to the package; a path ending
in "/" is a folder holding the layer's files directly, anything else one file) and the layers of the same
package it may include. It fails on:
  1. an include of the project's own headers that runs up the package order or up the layer order (a layer
     includes only itself and what its "may include" cell names; of a lower package a library includes
     libraries, testing includes libraries and testing, ros includes libraries and ros, a program anything but
     programs);
  2. a ROS header (ros/, nodelet/, actionlib/, *_msgs/, <pkg>/<Name>Config.h, ...) outside a ros layer, a
     program layer, a node entry point (*_node.cpp, *_main.cpp) or a test folder;
  3. a library source (listed in an add_library of the package's CMakeLists.txt) outside a library layer, or one
     library's sources spread over two layers; a C++ file outside the tests that lies in no layer;
  4. `int main(` in a library layer (ros, testing, library) other than a node entry point.
Files under a test/ or tests/ folder are exempt. Each violation prints as `file:line: what (rule N)`; the
exit status is 1 when there is any. Usage:
  check_layers.py [--root DIR] [--doc docs/architecture.md] [--package NAME ...] [--junit FILE]
"""
import argparse
import os
import pathlib
import re
import sys
import xml.etree.ElementTree as ElementTree

KINDS = ("ros", "program", "testing", "library")
CXX_SUFFIXES = (".cpp", ".cc", ".h", ".hpp")
ROS_PREFIXES = ("ros/", "roscpp/", "nodelet/", "pluginlib/", "actionlib/", "dynamic_reconfigure/",
                "diagnostic_updater/", "tf2_ros/", "tf/", "rosbag/", "topic_tools/", "class_loader/",
                "message_filters/", "image_transport/", "realtime_tools/")
ROS_MESSAGE_PACKAGE = re.compile(r"[a-z0-9_]+_msgs/")
GENERATED_CONFIG = re.compile(r"[a-z0-9_]+/[A-Za-z0-9_]+Config\.h")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
MAIN = re.compile(r"\bint\s+main\s*\(")
ENTRY_POINT = re.compile(r".*_(node|main)\.(cpp|cc)$")
TABLE_HEADER = ("package", "layer", "kind", "folders", "may include")


class Layer:
    def __init__(self, package, name, kind, folders, files, may_include, line):
        self.package, self.name, self.kind = package, name, kind
        self.folders, self.files = folders, files      # relative to the package directory
        self.may_include, self.line = may_include, line


class Table:
    """The layer table: packages top to bottom, each with its layers top to bottom."""

    def __init__(self):
        self.packages = []          # top to bottom
        self.layers = {}            # package -> [Layer], top to bottom
        self.errors = []            # (line, what)

    def rank(self, package):
        """0 for the bottom package; higher is further up."""
        return len(self.packages) - 1 - self.packages.index(package)

    def layer(self, package, name):
        return next((l for l in self.layers.get(package, []) if l.name == name), None)

    def below(self, layer):
        """The layers of layer's package listed under it."""
        layers = self.layers[layer.package]
        return layers[layers.index(layer) + 1:]


def backticked(cell):
    return re.findall(r"`([^`]+)`", cell)


def parse_table(doc_text):
    """The first markdown table whose header is TABLE_HEADER."""
    table = Table()
    rows, in_table = [], False
    for number, line in enumerate(doc_text.splitlines(), start=1):
        if not line.strip().startswith("|"):
            if in_table:
                break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not in_table:
            if tuple(c.lower() for c in cells) == TABLE_HEADER:
                in_table = True
            continue
        if all(re.fullmatch(r":?-+:?", c) for c in cells):
            continue
        rows.append((number, cells))
    if not in_table:
        table.errors.append((1, "no layer table (a table with columns " + " | ".join(TABLE_HEADER) + ")"))
        return table
    pending = []                    # (layer, may-include names) resolved once every layer is known
    for number, cells in rows:
        if len(cells) != len(TABLE_HEADER):
            table.errors.append((number, f"a row of {len(cells)} cells, the table has {len(TABLE_HEADER)}"))
            continue
        package, name, kind = (cells[0].strip("`"), cells[1].strip("`"), cells[2].strip("`"))
        if kind not in KINDS:
            table.errors.append((number, f"layer {package}/{name}: kind '{kind}' is none of {', '.join(KINDS)}"))
            continue
        if package not in table.layers:
            table.packages.append(package)
            table.layers[package] = []
        elif table.packages[-1] != package:
            table.errors.append((number, f"package {package}'s rows are not together"))
        paths = backticked(cells[3])
        folders = [p for p in paths if p.endswith("/")]
        files = [p for p in paths if not p.endswith("/")]
        layer = Layer(package, name, kind, folders, files, [], number)
        table.layers[package].append(layer)
        pending.append((layer, backticked(cells[4])))
    for layer, names in pending:
        below = table.below(layer)
        for name in names:
            target = table.layer(layer.package, name)
            if target is None:
                table.errors.append((layer.line, f"layer {layer.package}/{layer.name} may include '{name}', "
                                                 "which is no layer of its package"))
            elif target not in below:
                table.errors.append((layer.line, f"layer {layer.package}/{layer.name} may include "
                                                 f"'{name}', which is not below it"))
            elif not kind_may_include(layer.kind, target.kind):
                table.errors.append((layer.line, f"layer {layer.package}/{layer.name} ({layer.kind}) may not "
                                                 f"include {target.kind} layer '{name}'"))
            else:
                layer.may_include.append(target)
    return table


def kind_may_include(source, target):
    if target == "program":
        return False
    if source == "program":
        return True
    if source == "ros":
        return target in ("ros", "library")
    if source == "testing":
        return target in ("testing", "library")
    return target == "library"


def is_ros_header(path):
    return (path.startswith(ROS_PREFIXES) or bool(ROS_MESSAGE_PACKAGE.match(path))
            or bool(GENERATED_CONFIG.fullmatch(path)))


def is_test_path(relative):
    return any(part in ("test", "tests") for part in pathlib.PurePosixPath(relative).parts[:-1])


def find_packages(root):
    """{package name: directory} for every package.xml one folder down (xystage_*/) and under src/ (src/xystage_*/)."""
    packages = {}
    for pattern in ("*/package.xml", "src/*/package.xml"):
        for xml in sorted(root.glob(pattern)):
            name = ElementTree.parse(xml).getroot().findtext("name", "").strip()
            packages[name] = xml.parent
    return packages


# --- CMakeLists.txt: the sources of every add_library ---------------------------------------------------------

def cmake_commands(text):
    """(command, [(argument, line)]) of a CMakeLists.txt, comments dropped, quotes removed."""
    tokens, line = [], 1
    for match in re.finditer(r'#[^\n]*|"(?:[^"\\]|\\.)*"|[()]|[^\s()#"]+|\n', text):
        token = match.group(0)
        if token == "\n":
            line += 1
        elif not token.startswith("#"):
            tokens.append((token.strip('"'), line))
            line += token.count("\n")
    commands, i = [], 0
    while i + 1 < len(tokens):
        if tokens[i + 1][0] == "(" and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", tokens[i][0]):
            depth, args, j = 1, [], i + 2
            while j < len(tokens) and depth:
                if tokens[j][0] == "(":
                    depth += 1
                elif tokens[j][0] == ")":
                    depth -= 1
                if depth:
                    args.append(tokens[j])
                j += 1
            commands.append((tokens[i][0].lower(), args))
            i = j
        else:
            i += 1
    return commands


def library_sources(cmake_text):
    """{library: [(source relative to the package, line)]} from add_library, set() and list(APPEND) in order."""
    variables, libraries = {}, {}

    def expand(args):
        out = []
        for value, line in args:
            names = re.findall(r"\$\{([A-Za-z0-9_]+)\}", value)
            if names and re.fullmatch(r"\$\{[A-Za-z0-9_]+\}", value):
                out.extend(variables.get(names[0], []))
            else:
                out.append((value, line))
        return out

    for command, args in cmake_commands(cmake_text):
        if command == "set" and args:
            variables[args[0][0]] = expand(args[1:])
        elif command == "list" and len(args) >= 2 and args[0][0] == "APPEND":
            variables.setdefault(args[1][0], []).extend(expand(args[2:]))
        elif command == "add_library" and args:
            if any(a[0] in ("IMPORTED", "ALIAS", "INTERFACE") for a in args[1:]):
                continue
            sources = [(v, l) for v, l in expand(args[1:])
                       if v not in ("STATIC", "SHARED", "MODULE", "OBJECT", "EXCLUDE_FROM_ALL")]
            libraries.setdefault(args[0][0], []).extend(
                (v.replace("${CMAKE_CURRENT_SOURCE_DIR}/", ""), l) for v, l in sources)
    return libraries


# --- the check ------------------------------------------------------------------------------------------------

class Checker:
    def __init__(self, root, doc):
        self.root = root
        self.doc = doc
        self.packages = find_packages(root)
        self.table = parse_table(doc.read_text())
        self.violations = []        # (rule, file, line, what)
        self.directory_layer, self.file_layer = {}, {}
        for package, layers in self.table.layers.items():
            for layer in layers:
                for folder in layer.folders:
                    self.directory_layer[(package, folder.rstrip("/"))] = layer
                for f in layer.files:
                    self.file_layer[(package, f)] = layer

    def report(self, rule, path, line, what):
        self.violations.append((rule, self.relative(path), line, what))

    def relative(self, path):
        try:
            return str(pathlib.Path(path).relative_to(self.root))
        except ValueError:
            return str(path)

    def layer_of(self, package, relative):
        """The layer a file (relative to its package) belongs to, or None."""
        layer = self.file_layer.get((package, relative))
        if layer is None:
            parent = str(pathlib.PurePosixPath(relative).parent)
            layer = self.directory_layer.get((package, "" if parent == "." else parent))
        return layer

    def package_files(self, package):
        directory = self.packages[package]
        for path in sorted(directory.rglob("*")):
            if path.suffix in CXX_SUFFIXES and path.is_file():
                yield path, path.relative_to(directory).as_posix()

    def run(self, selected):
        doc_name = self.relative(self.doc)
        for line, what in self.table.errors:
            self.violations.append(("table", doc_name, line, what))
        for package in sorted(self.packages):
            if package not in self.table.layers:
                self.violations.append(("table", doc_name, 1, f"package {package} has no rows in the layer table"))
        for package in selected:
            if package not in self.packages:
                raise SystemExit(f"check_layers: no package '{package}' under {self.root}")
            if package in self.table.layers:
                self.check_package(package)
        return self.violations

    def check_package(self, package):
        directory = self.packages[package]
        placed = set()
        for path, relative in self.package_files(package):
            if is_test_path(relative):
                continue
            layer = self.layer_of(package, relative)
            if layer is None:
                self.report(3, path, 1, f"{package}: {relative} lies in no layer of {self.doc.name}'s table")
                continue
            placed.add(relative)
            self.check_file(package, layer, path, relative)
        cmake = directory / "CMakeLists.txt"
        if cmake.exists():
            self.check_libraries(package, cmake)

    def check_file(self, package, layer, path, relative):
        entry_point = bool(ENTRY_POINT.fullmatch(path.name))
        if entry_point:             # a node entry point is a program wherever it sits
            program = Layer(package, layer.name, "program", [], [], [layer] + self.table.below(layer), layer.line)
            program.base, layer = layer, program
        text = path.read_text(errors="replace")
        for number, line in enumerate(text.splitlines(), start=1):
            match = INCLUDE.match(line)
            if match:
                self.check_include(package, layer, path, number, match.group(1), match.group(2))
            if MAIN.search(line.split("//")[0]) and layer.kind != "program":
                self.report(4, path, number, f"int main( in {layer.kind} layer {package}/{layer.name}")

    def check_include(self, package, layer, path, number, delimiter, header):
        if is_ros_header(header):
            if layer.kind not in ("ros", "program"):
                self.report(2, path, number, f"ROS header <{header}> in {layer.kind} layer {package}/{layer.name}")
            return
        target = self.resolve(path, delimiter, header)
        if target is None:
            return
        target_package, target_relative = target
        if is_test_path(target_relative):
            self.report(1, path, number, f"includes {header}, a test file")
            return
        target_layer = self.layer_of(target_package, target_relative)
        if target_layer is None:
            return                  # reported where it lies (rule 3), when that package is checked
        where = f"{package}/{layer.name} ({layer.kind})"
        what = f"{target_package}/{target_layer.name} ({target_layer.kind})"
        if target_package == package:
            home = getattr(layer, "base", layer)
            if target_layer is not home and target_layer not in layer.may_include:
                direction = "up the layers" if target_layer not in self.table.below(home) else \
                    "a layer its row does not list"
                self.report(1, path, number, f"{where} includes {header} of {what}: {direction}")
        elif self.table.rank(target_package) > self.table.rank(package):
            self.report(1, path, number, f"{where} includes {header} of {what}: up the package order")
        elif not kind_may_include(layer.kind, target_layer.kind):
            self.report(1, path, number, f"{where} includes {header} of a lower package's {target_layer.kind} "
                                         f"layer {what}")

    def resolve(self, path, delimiter, header):
        """(package, path relative to it) of a project header, or None for a system or generated header."""
        if delimiter == '"':
            local = (path.parent / header).resolve()
            for package, directory in self.packages.items():
                if local.is_file() and directory.resolve() in local.parents:
                    return package, local.relative_to(directory.resolve()).as_posix()
        first = header.split("/")[0]
        if first in self.packages and first in self.table.layers:
            candidate = self.packages[first] / "include" / header
            if candidate.is_file():
                return first, candidate.relative_to(self.packages[first]).as_posix()
        return None

    def check_libraries(self, package, cmake):
        for library, sources in library_sources(cmake.read_text()).items():
            layers = {}
            for source, line in sources:
                if "$" in source or is_test_path(source):
                    continue
                layer = self.layer_of(package, source)
                if layer is None or layer.kind == "program":
                    where = "no layer" if layer is None else f"program layer {layer.name}"
                    self.report(3, cmake, line, f"library {library} lists {source}, which lies in {where}")
                    continue
                layers.setdefault(layer.name, (source, line))
            if len(layers) > 1:
                spread = ", ".join(f"{name} ({source})" for name, (source, _) in sorted(layers.items()))
                line = min(l for _, l in layers.values())
                self.report(3, cmake, line, f"library {library} is spread over layers {spread}")


def write_junit(path, violations, selected):
    suite = ElementTree.Element("testsuite", name="layers", tests="5")
    failures = 0
    for rule in ("table", 1, 2, 3, 4):
        case = ElementTree.SubElement(suite, "testcase", classname="layers", name=f"rule_{rule}")
        lines = [format_violation(v) for v in violations if v[0] == rule]
        if lines:
            failures += 1
            failure = ElementTree.SubElement(case, "failure", message=f"{len(lines)} violation(s)")
            failure.text = "\n".join(lines)
    suite.set("failures", str(failures))
    suite.set("errors", "0")
    out = ElementTree.SubElement(suite, "system-out")
    out.text = "packages checked: " + ", ".join(selected)
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    ElementTree.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


def format_violation(violation):
    rule, path, line, what = violation
    tag = "layer table" if rule == "table" else f"rule {rule}"
    return f"{path}:{line}: {what} ({tag})"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=str(pathlib.Path(__file__).resolve().parents[2]),
                        help="the repository root (default: the one holding this script)")
    parser.add_argument("--doc", help="the layer table's document (default: ROOT/docs/architecture.md)")
    parser.add_argument("--package", action="append", default=[],
                        help="check only this package (repeatable; default: every package)")
    parser.add_argument("--junit", help="also write the result as JUnit XML to this file")
    args = parser.parse_args(argv)
    root = pathlib.Path(args.root).resolve()
    doc = pathlib.Path(args.doc) if args.doc else root / "docs" / "architecture.md"
    if not doc.is_file():
        print(f"check_layers: no {doc}", file=sys.stderr)
        return 2
    checker = Checker(root, doc)
    selected = args.package or sorted(checker.packages)
    violations = checker.run(selected)
    for violation in violations:
        print(format_violation(violation))
    counts = {rule: sum(1 for v in violations if v[0] == rule) for rule in ("table", 1, 2, 3, 4)}
    print(f"{len(violations)} violation(s) in {', '.join(selected)}: " +
          ", ".join(f"rule {r}: {n}" if r != "table" else f"layer table: {n}" for r, n in counts.items()))
    if args.junit:
        write_junit(args.junit, violations, selected)
    return 1 if violations else 0


if __name__ == "__main__":
    sys.exit(main())
