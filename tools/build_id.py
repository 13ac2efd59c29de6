"""The firmware's build id: the first 8 hex digits of the git commit, as a number (0 outside git).

One place for the Makefile (`python3 tools/build_id.py` prints it) and PlatformIO's
extra_scripts hook (tools/pio_build_id.py); IDENTIFY reports it and `kiwi info` prints it.
"""
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def build_id(root=ROOT) -> int:
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    except OSError:
        return 0
    return int(head[:8], 16) if len(head) >= 8 else 0


if __name__ == "__main__":
    print(build_id(pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT))
