"""Scenario.from_file takes a regular file only: a FIFO blocked it forever (issue 26)."""
import os
import subprocess
import sys


def test_from_file_refuses_a_fifo_and_a_folder_at_once(tmp_path):
    fifo = tmp_path / "in.ini"
    os.mkfifo(fifo)
    # In a child under a time limit: a regression hangs there, not here.
    code = (
        "import sys, seqalloc\n"
        "for p in sys.argv[1:]:\n"
        "    try:\n"
        "        seqalloc.Scenario.from_file(p)\n"
        "    except seqalloc.InputError as e:\n"
        "        print(e)\n"
    )
    done = subprocess.run([sys.executable, "-c", code, str(fifo), str(tmp_path)],
                          capture_output=True, text=True, timeout=20, env=os.environ.copy())
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 2
    assert lines[0].endswith("in.ini: not a regular file (a FIFO)")
    assert lines[1].endswith(": not a file (a folder)")
