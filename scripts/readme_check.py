#!/usr/bin/env python3
"""The README is tested: runs, in order, every command of the code blocks marked to be typed.

    python3 scripts/readme_check.py [BUILD_DIR]        (default: build)

A block is run when the line before its opening fence is `<!-- readme-check: run -->`: in
README.md (the quick start, the tour, Python), then in docs/*.md (file-name order). Each line
of such a block runs with bash in a fresh `git clone` of this repository's HEAD (uncommitted
changes are not in it: commit first), from the clone's root, one after the other, as a new
user types them; the first line that fails fails the check with its text and its output.

Binaries: the clone's build/ is a link to BUILD_DIR (the build the test suite has just made
of the same commit), and build/ is on PATH (a bare `seqalloc` is build/seqalloc, as after
`cmake --install`). Building again in the clone would cost the ~10 minutes of a cold build;
what the check is for is the commands, the paths and the files they need, in a folder that
holds nothing but the repository.

Lines too long for the CI are listed in SKIP (not run; the reason is printed) or QUICK (run
with the variant printed). scripts/test.sh runs this after the Release suite.
"""
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import tempfile
import time

MARK = "<!-- readme-check: run -->"

# Lines not run, by the start of the command, and why.
SKIP = {
    "bash scripts/test.sh": "the test suite itself (it runs this check)",
    "scripts/optimality.sh": "~25 min of exact optimum searches; run it by hand",
}
# Lines run in a quicker variant: the start of the command, what is run instead, and why.
QUICK = {
    "bash scripts/quickstart.sh": (
        "SEQALLOC_NO_BUILD=1 bash scripts/quickstart.sh",
        "the packages are installed and build/ is built already (SEQALLOC_NO_BUILD=1)",
    ),
}

# Output that fails a line although it exits 0: a campaign that skipped runs did not bring
# what it needs (its models).
FAIL_OUTPUT = ["runs skipped: optional policies"]


def cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def marked_blocks(path):
    """The command lines of the marked ```sh blocks of one Markdown file, in order."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out = []
    i = 0
    while i < len(lines):
        if lines[i].strip() == MARK and i + 1 < len(lines) and lines[i + 1].startswith("```sh"):
            i += 2
            cmd = ""
            while i < len(lines) and not lines[i].startswith("```"):
                text = lines[i].rstrip()
                if text.endswith("\\"):
                    cmd += text[:-1] + " "
                else:
                    cmd += text
                    if cmd.strip() and not cmd.lstrip().startswith("#"):
                        out.append((f"{path.name}:{i + 1}", cmd.strip()))
                    cmd = ""
                i += 1
        i += 1
    return out


def commands(root):
    found = marked_blocks(root / "README.md")
    for doc in sorted((root / "docs").glob("*.md")):
        found += marked_blocks(doc)
    return found


def main():
    repo = pathlib.Path(__file__).resolve().parent.parent
    build = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else repo / "build").resolve()
    if not (build / "seqalloc").is_file():
        print(f"readme_check: {build}/seqalloc not found (build first)", file=sys.stderr)
        return 2
    dirty = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "-uno"],
                           capture_output=True, text=True).stdout.strip()
    if dirty:
        print("readme_check: note: uncommitted changes are not checked (the clone is HEAD)")
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="seqalloc_readme_"))
    clone = scratch / "seqalloc"
    subprocess.run(["git", "clone", "-q", str(repo), str(clone)], check=True)
    (clone / "build").symlink_to(build, target_is_directory=True)
    env = dict(os.environ)
    env["PATH"] = f"{clone / 'build'}{os.pathsep}{env.get('PATH', '')}"
    start = time.monotonic()
    todo = commands(clone)
    if not todo:
        print("readme_check: no marked blocks found", file=sys.stderr)
        return 1
    for where, cmd in todo:
        skip = next((r for p, r in SKIP.items() if cmd.startswith(p)), None)
        if skip:
            print(f"[skip] {where}: {cmd}\n       ({skip})", flush=True)
            continue
        run = cmd
        for prefix, (variant, why) in QUICK.items():
            if cmd.startswith(prefix):
                run = variant + cmd[len(prefix):]
                print(f"[quick] {where}: {cmd}\n        runs {variant} ({why})", flush=True)
        t0, c0 = time.monotonic(), cpu_seconds()
        p = subprocess.run(["bash", "-o", "pipefail", "-c", run], cwd=clone, env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           errors="replace")
        dt, cpu = time.monotonic() - t0, cpu_seconds() - c0
        bad = next((f for f in FAIL_OUTPUT if f in p.stdout), None)
        if p.returncode != 0 or bad:
            why = f"exit {p.returncode}" if p.returncode else f"printed '{bad}'"
            print(f"[FAIL {why}, {dt:.1f} s] {where}: {cmd}\n{p.stdout[-4000:]}", flush=True)
            print(f"readme_check: failed; the clone is kept in {clone}", file=sys.stderr)
            return 1
        print(f"[ok {dt:5.1f} s, cpu {cpu:5.1f} s] {where}: {cmd}", flush=True)
    print(f"readme_check: {len(todo)} lines in {time.monotonic() - start:.0f} s "
          f"(cpu {cpu_seconds():.0f} s)")
    shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
