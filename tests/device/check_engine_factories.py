#!/usr/bin/python3
"""Checks that the engine creates its tensors where the job's device is.

Every tensor factory in core/engine (zeros, ones, empty, full, arange,
linspace, eye, rand*, tensor) must take tensor options (an options value, a
tensor's .options(), TensorOptions(...)) or be a *_like; from_blob wraps host
memory and must be followed by .to(...) in the same statement. Loaders, which
build host tensors the model then moves (Model::On), are allow-listed.

Usage: check_engine_factories.py [ROOT]   (ROOT: the repository, default ..)
Prints one line per violation (file:line: call) and exits 1 when any.
"""
import os
import re
import sys

ENGINE = "core/engine"
# Files that build host tensors from files or seeds; Model::On and
# Generator/Vgg19Features::CopyTo move what they build.
LOADERS = {
    "core/engine/torch_file/",
    "core/engine/stylegan2/random_weights.cc",
    "core/engine/stylegan2/state_dict_layout.cc",
}
FACTORY = re.compile(
    r"\b(?:torch|at)::(zeros|ones|empty|full|arange|linspace|eye|rand|randn|"
    r"randint|randperm|tensor|from_blob)\s*\(")
# An options value: a name ending in opts/options (not a member access on
# it), a tensor's .options(), or TensorOptions(...).
OPTIONS = re.compile(
    r"\b\w*(?:opts|options)_?\b(?!\s*\.\s*[a-z_]+\b(?!\s*\())|"
    r"\.options\(\)|TensorOptions\(")


def strip_comments(text):
    """Comments and string literals blanked, line breaks kept."""
    out = re.sub(r"//[^\n]*", "", text)
    out = re.sub(r"/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group()),
                 out, flags=re.S)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', out)


def call_args(text, open_at):
    """The text inside the parentheses opening at text[open_at]."""
    depth = 0
    for i in range(open_at, len(text)):
        if text[i] in "([{":
            depth += 1
        elif text[i] in ")]}":
            depth -= 1
            if depth == 0:
                return text[open_at + 1:i], i
    return text[open_at + 1:], len(text)


def violations(root):
    found = []
    base = os.path.join(root, ENGINE)
    for folder, _, files in os.walk(base):
        for name in sorted(files):
            if not name.endswith((".cc", ".h")):
                continue
            path = os.path.join(folder, name)
            rel = os.path.relpath(path, root)
            if any(rel.startswith(p) for p in LOADERS):
                continue
            with open(path, encoding="utf-8") as f:
                text = strip_comments(f.read())
            for m in FACTORY.finditer(text):
                args, end = call_args(text, m.end() - 1)
                line = text.count("\n", 0, m.start()) + 1
                call = m.group(0) + args.strip()[:60] + ")"
                if m.group(1) == "from_blob":
                    statement = text[end:text.find(";", end)]
                    if ".to(" not in statement:
                        found.append(f"{rel}:{line}: {call} is not followed "
                                     "by .to(device)")
                elif not OPTIONS.search(args):
                    found.append(f"{rel}:{line}: {call} takes no tensor "
                                 "options")
    return found


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "..")
    if not os.path.isdir(os.path.join(root, ENGINE)):
        print(f"{root}: no {ENGINE} folder", file=sys.stderr)
        return 2
    found = violations(root)
    for v in found:
        print(v)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
