"""The mutation check: small deliberate bugs (tools/mutants.toml), one at a time in a copy of the tree, and the tests that must notice.

    python tools/mutate.py                 every mutant of the list (make mutate)
    python tools/mutate.py --quick         those marked quick (make test)
    python tools/mutate.py --only ID ...   the named ones

Each mutant replaces one exact snippet of one file, in a temporary copy of the tracked files;
its `tests` run there ("native" is the firmware's doctest suite, anything else pytest
arguments). A mutant is killed when they fail, survives when they pass; a mutant whose snippet
is no longer in its file is an error of the list. One marked `equivalent` is not run; its reason
is reported. The report (a table: mutant, behaviour, killed by) is printed and written to
build/mutation-report.md; the exit status is 1 if any mutant survived or the list is stale.

Written here rather than with mutmut: mutmut makes its own mutants of Python code by operator
(hundreds, most of them in code no user's safety rests on) and cannot touch the C++ firmware,
while this list names the behaviours the robot's safety and results rest on, across both.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass

ROOT = pathlib.Path(__file__).resolve().parent.parent
LIST = ROOT / "tools" / "mutants.toml"
REPORT = ROOT / "build" / "mutation-report.md"
TIMEOUT_S = 900  # one mutant's tests; a mutant that hangs them is killed (reported so)


@dataclass(frozen=True)
class Mutant:
    id: str
    behaviour: str
    file: str
    find: str
    replace: str
    tests: tuple[str, ...]
    quick: bool = False
    equivalent: str = ""


def load(path: pathlib.Path = LIST) -> list[Mutant]:
    """The list, checked: unique ids, files that exist, each snippet found exactly once."""
    try:
        entries = tomllib.loads(path.read_text(encoding="utf-8"))["mutant"]
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError) as exc:
        raise SystemExit(f"mutate: cannot read {path}: {exc}") from None
    mutants, seen = [], set()
    for e in entries:
        m = Mutant(e["id"], e["behaviour"], e["file"], e["find"], e["replace"], tuple(e["tests"]),
                   e.get("quick", False), e.get("equivalent", ""))
        if m.id in seen:
            raise SystemExit(f"mutate: mutant {m.id} listed twice")
        seen.add(m.id)
        mutants.append(m)
    return mutants


def _copy_tree(into: pathlib.Path) -> None:
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True).stdout.decode().split("\0")
    for name in filter(None, files):
        src = ROOT / name
        if src.is_file():
            dst = into / name
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


def _command(tests: tuple[str, ...]) -> list[list[str]]:
    python = str(ROOT / ".venv" / "bin" / "python") if (ROOT / ".venv" / "bin" / "python").exists() else sys.executable
    commands, pytest_args = [], [t for t in tests if t != "native"]
    if "native" in tests:
        commands.append(["make", "-s", "firmware-test"])
    if pytest_args:
        commands.append([python, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "--hypothesis-seed=0", *pytest_args])
    return commands


def _first_failure(output: str) -> str:
    for pattern in (r"^FAILED (\S+)", r"^ERROR (\S+)", r"TEST CASE:\s+(.+)$", r"error: (.+)$"):
        found = re.search(pattern, output, re.MULTILINE)
        if found:
            return found.group(1).strip()
    return "exit status non-zero"


def run_mutant(m: Mutant) -> dict:
    """Apply one mutant in a fresh copy and run its tests: its outcome."""
    if m.equivalent:
        return dict(mutant=m, status="equivalent", by=m.equivalent, seconds=0.0)
    source = (ROOT / m.file).read_text(encoding="utf-8")
    if source.count(m.find) != 1:
        return dict(mutant=m, status="stale", by=f"snippet found {source.count(m.find)} times in {m.file}", seconds=0.0)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix=f"kiwi-mutant-{m.id}-") as tmp:
        tree = pathlib.Path(tmp)
        _copy_tree(tree)
        (tree / m.file).write_text(source.replace(m.find, m.replace), encoding="utf-8")
        for command in _command(m.tests):
            try:
                done = subprocess.run(command, cwd=tree, capture_output=True, text=True, timeout=TIMEOUT_S)
            except subprocess.TimeoutExpired:
                return dict(mutant=m, status="killed", by=f"timeout after {TIMEOUT_S} s", seconds=time.monotonic() - start)
            if done.returncode != 0:
                return dict(mutant=m, status="killed", by=_first_failure(done.stdout + done.stderr),
                            seconds=time.monotonic() - start)
    return dict(mutant=m, status="survived", by="-", seconds=time.monotonic() - start)


def report(results: list[dict]) -> str:
    lines = ["| mutant | behaviour | outcome | killed by / why | s |", "|---|---|---|---|---|"]
    for r in results:
        m = r["mutant"]
        lines.append(f"| `{m.id}` | {m.behaviour} | {r['status']} | {r['by']} | {r['seconds']:.0f} |")
    counts = {s: sum(r["status"] == s for r in results) for s in ("killed", "survived", "equivalent", "stale")}
    lines.append("")
    lines.append(", ".join(f"{n} {s}" for s, n in counts.items()))
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only the mutants marked quick (make test)")
    parser.add_argument("--only", nargs="+", metavar="ID", help="only these mutants")
    parser.add_argument("--jobs", type=int, default=2, help="mutants run at once (default 2)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    mutants = load()
    if args.only:
        unknown = set(args.only) - {m.id for m in mutants}
        if unknown:
            parser.error(f"no such mutant: {', '.join(sorted(unknown))}")
        mutants = [m for m in mutants if m.id in args.only]
    elif args.quick:
        mutants = [m for m in mutants if m.quick]
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        results = []
        for r in pool.map(run_mutant, mutants):
            print(f"{r['mutant'].id}: {r['status']} ({r['by']})", flush=True)
            results.append(r)
    text = report(results)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(text + "\n", encoding="utf-8")
    print(text)
    return 1 if any(r["status"] in ("survived", "stale") for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
