"""The emulated robot driven open loop, over a real pty (real time) and in lockstep: the link and kinematics demo.

1. Starts `kiwi emulate --pty` (real time, as a robot would be), identifies it with `kiwi info`.
2. Drives the emulated robot open loop around a 0.6 m square through the kinematics, in lockstep
   (emu://), and prints the link statistics and the pose error against the ground truth; writes
   out/demo_drive.png and out/demo_drive.jsonl.
"""
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "out"
KIWI = [sys.executable, "-m", "host.cli"]


def main():
    OUT.mkdir(exist_ok=True)
    print("== the emulated robot on a pseudo-terminal, in real time")
    emulator = subprocess.Popen(KIWI + ["emulate", "--pty", "--for", "20"], cwd=ROOT, stdout=subprocess.PIPE,
                                text=True)
    try:
        line = emulator.stdout.readline().strip()
        print(line)
        device = line.rsplit(" ", 1)[-1]
        time.sleep(0.2)
        subprocess.run(KIWI + ["info", "--port", device, "--listen", "1"], cwd=ROOT, check=True)
    finally:
        emulator.terminate()
        emulator.wait(5)
    print("\n== open loop around a 0.6 m square, lockstep emulator (emu://empty)")
    subprocess.run(KIWI + ["drive", "--port", "emu://empty?seed=1", "--legs",
                           "0.3,0,0,2;0,0.3,0,2;-0.3,0,0,2;0,-0.3,0,2",
                           "--log", str(OUT / "demo_drive.jsonl"), "--plot", str(OUT / "demo_drive.png")],
                   cwd=ROOT, check=True)
    print(f"\nwrote {OUT / 'demo_drive.png'} and {OUT / 'demo_drive.jsonl'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
