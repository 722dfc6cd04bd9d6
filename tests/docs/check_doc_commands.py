#!/usr/bin/env python3
"""Every `build/demcal ...` command in the user's pages (README, docs/, data/scenes/, experiments/*/README)
parses: run with DEMCAL_PARSE_ONLY=1 (parse and check the command line, run nothing), it must exit 0,
so a renamed flag or subcommand breaks the build, not a user. `[--flag]` marks an optional flag: both
forms are checked. Usage: check_doc_commands.py SOURCE_DIR DEMCAL_BINARY"""
import glob
import os
import re
import shlex
import subprocess
import sys


def commands(path):
    """The demcal command lines of a Markdown file's code blocks, continuation lines joined."""
    out, in_block, pending = [], False, ""
    for number, line in enumerate(open(path, encoding="utf-8"), 1):
        if line.lstrip().startswith("```"):
            in_block, pending = not in_block, ""
            continue
        if not in_block:
            continue
        text = pending + line.rstrip("\n")
        if text.endswith("\\"):
            pending = text[:-1] + " "
            continue
        pending = ""
        text = text.split(" #", 1)[0].strip()
        if re.match(r"^(build/)?demcal \S", text):
            out.append((number, text))
    return out


def variants(text):
    """`[--x]` optional parts: the line without them and with them."""
    optional = re.findall(r"\[(--[^\]]+)\]", text)
    bare = re.sub(r"\s*\[--[^\]]+\]", "", text)
    return [bare] + ([re.sub(r"\[(--[^\]]+)\]", r"\1", text)] if optional else [])


def main():
    source, binary = sys.argv[1], sys.argv[2]
    pages = [os.path.join(source, "README.md")] + sorted(glob.glob(os.path.join(source, "docs", "*.md")))
    pages += [os.path.join(source, "data", "scenes", "README.md")] + sorted(glob.glob(os.path.join(source, "experiments", "*", "README.md")))
    env = dict(os.environ, DEMCAL_PARSE_ONLY="1")
    checked, failed = 0, []
    for page in pages:
        for number, text in commands(page):
            for line in variants(text):
                args = shlex.split(line)[1:]
                r = subprocess.run([binary] + args, cwd=source, env=env, capture_output=True, text=True, timeout=60)
                checked += 1
                if r.returncode != 0:
                    failed.append(f"{os.path.relpath(page, source)}:{number}: `{line}` exits {r.returncode}: {(r.stderr or r.stdout).strip()[:300]}")
    for f in failed:
        print(f)
    print(f"{checked} documented commands checked, {len(failed)} fail")
    if checked < 20:
        print("too few commands found: the extraction is broken")
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
