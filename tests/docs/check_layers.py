#!/usr/bin/env python3
"""The layering of docs/design.md ("Layers"), checked: every `#include "..."` of a folder in its
table, and every project library a target of that folder links, must be the folder itself or one
the table lets it use. The table is read from the document, so the rule and the check are one.

  check_layers.py [--source ROOT]     exit 0 when the code keeps the table, 1 with one line per
                                      breach (FILE:LINE: what it uses and what it may use)
"""
import argparse
import os
import re
import sys

TABLE_HEADING = "## Layers"
INCLUDE = re.compile(r'^\s*#\s*include\s*(?:"([^"]+)"|<([^>]+)>)')
SOURCE_SUFFIXES = (".hpp", ".cpp", ".h", ".cc", ".ipp")
ANY = object()  # a row whose cell says "any": every folder of the table


def read_table(design_md):
    """{folder: set of folders it may use} from the document's Layers table."""
    with open(design_md, encoding="utf-8") as f:
        text = f.read()
    start = text.find("\n" + TABLE_HEADING)
    if start < 0:
        raise SystemExit(f"{design_md}: no '{TABLE_HEADING}' section")
    section = text[start + 1:]
    end = section.find("\n## ")
    section = section if end < 0 else section[:end]
    table = {}
    for lineno, line in enumerate(section.splitlines(), 1):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or not cells[0].startswith("`"):
            continue
        folder = cells[0].strip("`")
        table[folder] = ANY if cells[1] == "any" else set(re.findall(r"`([^`]+)`", cells[1]))
    if not table:
        raise SystemExit(f"{design_md}: the '{TABLE_HEADING}' section has no table rows")
    for folder, uses in table.items():
        if uses is ANY:
            table[folder] = set(table) - {folder}
            continue
        unknown = uses - table.keys()
        if unknown:
            raise SystemExit(f"{design_md}: row `{folder}` uses {sorted(unknown)}, not in the table")
    return table


def folder_of(path, table):
    """The table's folder holding a repository path (the longest match), or None."""
    best = None
    for folder in table:
        if path == folder or path.startswith(folder + "/"):
            if best is None or len(folder) > len(best):
                best = folder
    return best


def breach(owner, target, table, where, what):
    """The message for `owner` using folder `target` (`what` says how), or None when allowed."""
    if target is None or target == owner or target in table[owner]:
        return None
    allowed = " ".join(sorted(table[owner])) or "nothing of the project"
    return f"{where}: {what} (layer {target}); {owner} may use only: {allowed}"


def resolve_include(root, rel_dir, name, quoted):
    """The repository path an include names, or None when it is not a project file."""
    if quoted and os.path.isfile(os.path.join(root, rel_dir, name)):
        return os.path.normpath(os.path.join(rel_dir, name))
    return os.path.normpath(name)


def check_includes(root, table):
    problems = []
    for folder in sorted(table):
        base = os.path.join(root, folder)
        if not os.path.isdir(base):
            continue
        for dirpath, _, files in os.walk(base):
            rel_dir = os.path.relpath(dirpath, root)
            for name in sorted(files):
                rel = os.path.join(rel_dir, name)
                if not name.endswith(SOURCE_SUFFIXES) or folder_of(rel, table) != folder:
                    continue
                with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
                    for lineno, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        target = resolve_include(root, rel_dir, m.group(1) or m.group(2),
                                                 m.group(1) is not None)
                        p = breach(folder, folder_of(target, table), table, f"{rel}:{lineno}",
                                   f"includes {target}")
                        if p:
                            problems.append(p)
    return problems


def cmake_files(root):
    for dirpath, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if not d.startswith((".", "build"))]
        for name in files:
            if name == "CMakeLists.txt" or name.endswith(".cmake"):
                yield os.path.join(dirpath, name)


def cmake_calls(text, command):
    """(line, argument words) of every call of a CMake command, comments dropped."""
    code = re.sub(r"#[^\n]*", "", text)
    for m in re.finditer(rf"\b{command}\s*\(([^)]*)\)", code, re.IGNORECASE):
        yield code.count("\n", 0, m.start()) + 1, m.group(1).split()


def library_folders(root, table):
    """{target: table folder} of the project's libraries, placed by their first source file."""
    owner = {}
    for path in cmake_files(root):
        rel_dir = os.path.relpath(os.path.dirname(path), root)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        globs = {}
        for _, words in cmake_calls(text, "file"):
            if len(words) > 2 and words[0].upper() == "GLOB":
                pattern = words[-1].replace("${CMAKE_CURRENT_SOURCE_DIR}/", "")
                globs["${" + words[1] + "}"] = pattern
        for _, words in cmake_calls(text, "add_(?:library|executable)"):
            sources = [w for w in words[1:] if w not in ("STATIC", "SHARED", "INTERFACE", "OBJECT")]
            first = globs.get(sources[0], sources[0]) if sources else ""
            place = os.path.normpath(os.path.join(rel_dir, os.path.dirname(first)))
            owner[words[0]] = folder_of(place, table)
    return owner


def check_links(root, table):
    owner = library_folders(root, table)
    problems = []
    keywords = {"PUBLIC", "PRIVATE", "INTERFACE"}
    for path in sorted(cmake_files(root)):
        rel = os.path.relpath(path, root)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        for line, words in cmake_calls(text, "target_link_libraries"):
            if not words or owner.get(words[0]) is None:
                continue
            for lib in words[1:]:
                if lib in keywords or lib not in owner:
                    continue
                p = breach(owner[words[0]], owner[lib], table, f"{rel}:{line}",
                           f"{words[0]} links {lib}")
                if p:
                    problems.append(p)
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", default=os.path.join(os.path.dirname(__file__), "..", ".."))
    args = ap.parse_args()
    root = os.path.abspath(args.source)
    table = read_table(os.path.join(root, "docs", "design.md"))
    problems = check_includes(root, table) + check_links(root, table)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} use(s) against the layers of docs/design.md", file=sys.stderr)
        return 1
    print(f"layers kept: {len(table)} folders of docs/design.md checked")
    return 0


if __name__ == "__main__":
    sys.exit(main())
