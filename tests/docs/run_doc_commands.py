#!/usr/bin/env python3
"""Runs every shell command of README.md and docs/*.md verbatim, after the quick start.

A command is a line (continuation lines joined) of a fenced code block tagged sh, bash, shell or
console, or of an untagged block whose first line starts like a command (a repository path under
tools/ or build/, cmake, ctest, sudo, journalctl, python3, a variable assignment or $VAR/).
Untagged blocks that are command synopses (a bare `hips ...` or ALL-CAPS placeholders such as
RECORDING or TRACK) and blocks of file contents or output are not commands.

Each block runs in one bash process (so `K=$(...)` carries to the next line), command by command
in file order; a failed command is reported and the block goes on. Commands that build the tree
(`cmake ...`, tools/quickstart.sh) run in the source tree; all others run in a scratch copy of
it (build/ linked to the real one), so their relative outputs land in a temp folder. Commands
that need real hardware, a package install or ../shared/data, or that would run this test
again, are listed and skipped by name (SKIPS below). Exit status 1 when any command failed.

Usage: run_doc_commands.py [--source DIR] [--list] [--keep] [--timeout S]
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

COMMAND_LANGS = {"sh", "bash", "shell", "console"}
COMMAND_START = re.compile(
    r"^(tools/|build/|cmake |ctest |sudo |journalctl |/usr/bin/python3 |python3 |"
    r"[A-Za-z_][A-Za-z0-9_]*=|\$[A-Za-z_][A-Za-z0-9_]*/)")
# A placeholder argument: an ALL-CAPS word standing alone (not VAR=, not $VAR, not -X).
PLACEHOLDER = re.compile(r"(?<![\w$=/.-])[A-Z][A-Z0-9_]{2,}(?![\w=])")
IN_SOURCE_TREE = re.compile(r"^(cmake |tools/quickstart\.sh\b)")

# (pattern, reason): a command matching the pattern is not run. Keep this list short.
SKIPS = [
    (r"^tools/test\.sh\b", "runs the whole test suite, this test included"),
    (r"^ctest --preset\b|&& ctest --preset\b", "runs the whole test suite, this test included"),
    (r"^sudo |^sudoedit |^journalctl -u hips\b", "installs on / reads the unit itself (real hardware)"),
    (r"tools/cross-build\.sh\b", "needs a package install (cross compilers, qemu-user)"),
    (r"shared/data|_eval\.py\b|datasets_eval_|-L data\b|/tmp/b07/",
     "needs ../shared/data"),
    (r"sensor_logger_import\.py|hips replay walk\.csv",
     "needs a phone's Sensor Logger recording (real hardware)"),
]


def fenced_blocks(path):
    """Yields (first_line_no, lang, [(line_no, text)]) for each fenced code block."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    block = None
    for no, line in enumerate(lines, 1):
        fence = re.match(r"^\s*```\s*([\w+-]*)", line)
        if fence and block is None:
            block = (no + 1, fence.group(1).lower(), [])
        elif fence:
            yield block
            block = None
        elif block is not None:
            block[2].append((no, line))


def logical_lines(body):
    """Joins backslash continuations; drops blank and comment-only lines."""
    out, pending, start = [], "", 0
    for no, text in body:
        if not pending:
            start = no
        if text.rstrip().endswith("\\"):
            pending += text.rstrip()[:-1] + " "
            continue
        full = (pending + text).strip()
        pending = ""
        if full and not full.startswith("#"):
            out.append((start, full))
    return out


def is_command_block(lang, commands):
    if not commands:
        return False
    if lang in COMMAND_LANGS:
        return True
    if lang:
        return False  # toml, xml, text, ...
    first = commands[0][1]
    if first.startswith("hips "):
        return False  # a synopsis: nothing called `hips` is on PATH after the quick start
    if not COMMAND_START.match(first):
        return False
    return not any(PLACEHOLDER.search(c) for _, c in commands)


def skip_reason(command):
    for pattern, reason in SKIPS:
        if re.search(pattern, command):
            return reason
    return None


def collect(source):
    docs = ["README.md"] + sorted(os.path.relpath(p, source)
                                  for p in glob.glob(os.path.join(source, "docs", "*.md")))
    blocks = []
    for doc in docs:
        for first_no, lang, body in fenced_blocks(os.path.join(source, doc)):
            commands = logical_lines(body)
            if is_command_block(lang, commands):
                blocks.append((doc, first_no, commands))
    return blocks


def run_block(doc, commands, source, scratch, timeout):
    """Runs one block's commands in one bash; returns [(line_no, command, rc)]."""
    status = os.path.join(scratch, ".doc_status")
    script = ["set +e"]
    for i, (no, command) in enumerate(commands):
        where = source if IN_SOURCE_TREE.match(command) else scratch
        script.append(f"cd {shlex_quote(where)}")
        script.append(f"echo; echo '== {doc}:{no}: '{shlex_quote(command)}")
        script.append(command)
        script.append(f"echo \"{i} $?\" >> {shlex_quote(status)}")
    if os.path.exists(status):
        os.remove(status)
    try:
        subprocess.run(["bash", "-c", "\n".join(script)], timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        print(f"{doc}: block timed out after {timeout} s")
    rcs = {}
    if os.path.exists(status):
        with open(status, encoding="utf-8") as f:
            for line in f:
                i, rc = line.split()
                rcs[int(i)] = int(rc)
    return [(no, c, rcs.get(i, -1)) for i, (no, c) in enumerate(commands)]


def shlex_quote(s):
    return "'" + s.replace("'", "'\"'\"'") + "'"


def make_scratch(source):
    scratch = tempfile.mkdtemp(prefix="hips_doc_commands_")
    ignore = shutil.ignore_patterns(".git", "build", "build-*", "out", "__pycache__")
    for entry in os.listdir(source):
        src = os.path.join(source, entry)
        if entry in (".git", "build", "out") or entry.startswith("build-"):
            continue
        if os.path.isdir(src):
            shutil.copytree(src, os.path.join(scratch, entry), symlinks=True, ignore=ignore)
        else:
            shutil.copy2(src, os.path.join(scratch, entry))
    os.symlink(os.path.join(source, "build"), os.path.join(scratch, "build"))
    return scratch


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--source", default=os.path.join(os.path.dirname(__file__), "..", ".."))
    ap.add_argument("--list", action="store_true", help="list the commands and skips, run none")
    ap.add_argument("--keep", action="store_true", help="keep the scratch copy")
    ap.add_argument("--timeout", type=float, default=3000.0, help="per block, seconds")
    args = ap.parse_args()
    source = os.path.realpath(args.source)
    blocks = collect(source)

    to_run, skipped = [], []
    for doc, first_no, commands in blocks:
        runnable = []
        for no, command in commands:
            reason = skip_reason(command)
            (skipped.append((doc, no, command, reason)) if reason
             else runnable.append((no, command)))
        if runnable:
            to_run.append((doc, runnable))

    print("Skipped (need real hardware, a package install or ../shared/data, or run this test):")
    for doc, no, command, reason in skipped:
        print(f"  {doc}:{no}: {command}\n      -> {reason}")
    if args.list:
        print("Commands:")
        for doc, commands in to_run:
            for no, command in commands:
                print(f"  {doc}:{no}: {command}")
        return 0

    os.makedirs(os.path.join(source, "build"), exist_ok=True)
    scratch = make_scratch(source)
    results = []
    try:
        for doc, commands in to_run:
            results += [(doc, no, c, rc)
                        for no, c, rc in run_block(doc, commands, source, scratch, args.timeout)]
    finally:
        if args.keep:
            print(f"scratch copy kept: {scratch}")
        else:
            shutil.rmtree(scratch, ignore_errors=True)

    failed = [r for r in results if r[3] != 0]
    print(f"\n{len(results) - len(failed)} of {len(results)} commands succeeded, "
          f"{len(skipped)} skipped.")
    for doc, no, command, rc in failed:
        what = "not reached (block timed out)" if rc < 0 else f"exit {rc}"
        print(f"FAILED {doc}:{no}: {what}: {command}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
