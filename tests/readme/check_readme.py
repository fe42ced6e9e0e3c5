#!/usr/bin/python3
# Exercises the commands of README.md: for every line of an ```sh block that starts with
# build/bin/, the binary must exist and its --help must document every --flag used; the lines
# that run by themselves (not the server and drone daemons, which the integration tests run)
# are executed, with /tmp/ paths moved into a temporary folder, and must exit 0.
import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile

DAEMONS = {"skylane-server", "skylane-drone"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--bin", required=True)
    a = ap.parse_args()
    a.bin = os.path.abspath(a.bin)
    text = open(os.path.join(a.root, "README.md")).read()
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    lines = [l.strip() for b in blocks for l in b.splitlines() if l.strip().startswith("build/bin/")]
    if not lines:
        print("FAIL: no build/bin commands found in README.md")
        return 1
    tmp = tempfile.mkdtemp(prefix="readme-")
    failures = 0
    for line in lines:
        argv = shlex.split(line.replace("/tmp/", tmp + "/"))
        exe = os.path.join(a.bin, os.path.basename(argv[0]))
        name = os.path.basename(exe)
        if not os.access(exe, os.X_OK):
            print(f"FAIL: {line}: {exe} missing")
            failures += 1
            continue
        # Subcommands (skylane-map generate, skylane-drp score) have their own --help.
        sub = ([x for x in argv[1:2] if not x.startswith("-")]
               if name in ("skylane-map", "skylane-drp", "skylane-replay") else [])
        h = subprocess.run([exe] + sub + ["--help"], capture_output=True, text=True, timeout=30)
        for flag in [x.split("=")[0] for x in argv[1:] if x.startswith("--")]:
            if not re.search(re.escape(flag) + r"\b", h.stdout + h.stderr):
                print(f"FAIL: {line}: {name} does not document {flag}")
                failures += 1
        if name in DAEMONS:
            print(f"ok (flags): {line}")
            continue
        r = subprocess.run([exe] + argv[1:], capture_output=True, text=True, timeout=240, cwd=tmp)
        if r.returncode != 0:
            print(f"FAIL: {line}: exit {r.returncode}\n{r.stderr[-2000:]}")
            failures += 1
        else:
            print(f"ok (ran): {line}")
    print(f"{len(lines) - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
