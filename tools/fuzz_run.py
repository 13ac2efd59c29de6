"""Runs every fuzz target: replays tests/fuzz/regressions/, fuzzes each for a while, prints the figures.

Usage: python tools/fuzz_run.py [--seconds S] [--targets NAME,...] [--fresh]
  (make fuzz: S = FUZZ_S, default 60; make test: S = FUZZ_TEST_S, default 10)

The targets are build/fuzz/fuzz_* (libFuzzer, built by make fuzz-build) and the atheris
differential check tests/fuzz/fuzz_codec_diff.py. Each fuzzes from build/fuzz/corpus/NAME (kept
between runs; --fresh starts it again from the seeds alone) and build/fuzz/seeds/NAME, with
its dictionary, under nice. Its log is build/fuzz/logs/NAME.log, a finding's input lands in
build/fuzz/artifacts/NAME/. Prints per target: executions, libFuzzer's coverage (cov: edges,
ft: features), corpus size, findings; writes the same table to build/fuzz/summary.txt. Exits 1
on any finding (a failed regression replay included), naming the input.
"""
import argparse
import os
import pathlib
import re
import shutil
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUILD = ROOT / "build" / "fuzz"
REGRESSIONS = ROOT / "tests" / "fuzz" / "regressions"
ATHERIS_TARGET = ROOT / "tests" / "fuzz" / "fuzz_codec_diff.py"
NICE = 10
# libFuzzer's per-input limit: far above the slowest input seen, so only a hang trips it.
INPUT_TIMEOUT_S = 20
_STATUS = re.compile(r"^#(\d+)\s+\w+\s+cov: (\d+) ft: (\d+) corp: (\d+)/(\S+)")
_EXECUTED = re.compile(r"stat::number_of_executed_units: (\d+)")


def targets() -> dict[str, list[str]]:
    """name -> the command that runs it (before libFuzzer's flags)."""
    found = {p.name.removeprefix("fuzz_"): [str(p)] for p in sorted(BUILD.glob("fuzz_*")) if os.access(p, os.X_OK)}
    found["codec_diff"] = [sys.executable, str(ATHERIS_TARGET)]
    return found


def dictionary(name: str) -> pathlib.Path:
    return BUILD / ("raw.dict" if name.startswith("raw") else "framed.dict")


def _run(command: list[str], log: pathlib.Path) -> int:
    with log.open("a") as out:
        return subprocess.run(command, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT,
                              preexec_fn=lambda: os.nice(NICE)).returncode


def replay(name: str, command: list[str], log: pathlib.Path) -> list[str]:
    """The regression inputs of a target that fail it now."""
    failing = []
    for path in sorted((REGRESSIONS / name).glob("*")) if (REGRESSIONS / name).is_dir() else []:
        if path.is_file() and path.suffix != ".md" and _run(command + [str(path)], log) != 0:
            failing.append(str(path.relative_to(ROOT)))
    return failing


def fuzz(name: str, command: list[str], seconds: int, fresh: bool) -> dict:
    corpus, seeds = BUILD / "corpus" / name, BUILD / "seeds" / name
    artifacts, log = BUILD / "artifacts" / name, BUILD / "logs" / f"{name}.log"
    if fresh:
        shutil.rmtree(corpus, ignore_errors=True)
    for folder in (corpus, artifacts, log.parent):
        folder.mkdir(parents=True, exist_ok=True)
    log.write_text("")
    before = set(artifacts.iterdir())
    failing = replay(name, command, log)
    started = time.monotonic()
    code = _run(command + [f"-max_total_time={seconds}", "-print_final_stats=1", f"-timeout={INPUT_TIMEOUT_S}",
                           f"-dict={dictionary(name)}", f"-artifact_prefix={artifacts}/", str(corpus), str(seeds)], log)
    elapsed = time.monotonic() - started
    text = log.read_text(errors="replace")
    status = [m for m in map(_STATUS.match, text.splitlines()) if m]
    executed = _EXECUTED.findall(text)
    new = sorted(str(p.relative_to(ROOT)) for p in set(artifacts.iterdir()) - before)
    findings = failing + new + ([f"exit {code}, see {log.relative_to(ROOT)}"] if code and not new else [])
    last = status[-1] if status else None
    return {"name": name, "seconds": elapsed, "executions": int(executed[-1]) if executed else 0,
            "cov": int(last.group(2)) if last else 0, "ft": int(last.group(3)) if last else 0,
            "corpus": int(last.group(4)) if last else 0, "corpus_size": last.group(5) if last else "-",
            "findings": findings}


def table(rows: list[dict]) -> str:
    lines = ["| target | seconds | executions | exec/s | cov | ft | corpus | findings |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        rate = r["executions"] / r["seconds"] if r["seconds"] else 0
        lines.append(f"| {r['name']} | {r['seconds']:.0f} | {r['executions']} | {rate:.0f} | {r['cov']} | {r['ft']} | "
                     f"{r['corpus']} ({r['corpus_size']}) | {len(r['findings'])} |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=int, default=60, help="fuzzing time per target")
    parser.add_argument("--targets", help="comma-separated names (default: all)")
    parser.add_argument("--fresh", action="store_true", help="start each corpus again from the seeds")
    args = parser.parse_args(argv)
    if args.seconds < 1:
        raise SystemExit(f"fuzz_run: --seconds must be at least 1, got {args.seconds}")
    every = targets()
    chosen = args.targets.split(",") if args.targets else list(every)
    unknown = [n for n in chosen if n not in every]
    if unknown or not (BUILD / "seeds").is_dir():
        raise SystemExit(f"fuzz_run: no target {', '.join(unknown)} (make fuzz-build first)" if unknown
                         else "fuzz_run: no seeds in build/fuzz (make fuzz-build first)")
    rows = []
    for name in chosen:
        print(f"fuzz {name}: {args.seconds} s", flush=True)
        rows.append(fuzz(name, every[name], args.seconds, args.fresh))
        for finding in rows[-1]["findings"]:
            print(f"  finding: {finding}", flush=True)
    summary = table(rows)
    (BUILD / "summary.txt").write_text(summary + "\n")
    print(summary)
    found = [f"{r['name']}: {f}" for r in rows for f in r["findings"]]
    if found:
        raise SystemExit(f"fuzz_run: {len(found)} finding(s), first {found[0]}")


if __name__ == "__main__":
    main()
