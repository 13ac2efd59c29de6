"""Reads one option of one environment of platformio.ini, as PlatformIO resolves it.

Hand-written because PlatformIO itself cannot run here (its registry is unreachable) and
configparser's interpolation uses ``${section:option}``, not PlatformIO's
``${section.option}``. Handles ``extends`` and ``${env:NAME.option}`` references.

Usage: python3 tools/pio_env.py ENV OPTION [--list]
  prints the value on one line (multi-line values joined by spaces); --list prints the
  source files the environment's build_src_filter selects, one per line.
"""
import configparser
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
_REF = re.compile(r"\$\{([^}]+)\}")


def load(path=ROOT / "platformio.ini"):
    parser = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";",))
    parser.optionxform = str
    if not parser.read(path):
        raise SystemExit(f"pio_env: cannot read {path}")
    return parser


def option(parser, env, name):
    """Value of option `name` in section `env:NAME` (or another section), with extends."""
    section = env if ":" in env or env == "platformio" else f"env:{env}"
    seen = set()
    while True:
        if section in seen:
            raise SystemExit(f"pio_env: extends loop at [{section}]")
        seen.add(section)
        if not parser.has_section(section):
            raise SystemExit(f"pio_env: no section [{section}] in platformio.ini")
        if parser.has_option(section, name):
            return _expand(parser, parser.get(section, name))
        if not parser.has_option(section, "extends"):
            return ""
        section = parser.get(section, "extends").strip()


def _expand(parser, value):
    def repl(match):
        ref_section, _, ref_option = match.group(1).rpartition(".")
        return option(parser, ref_section, ref_option)

    return " ".join(_REF.sub(repl, value).split())


def sources(parser, env):
    """Files of src_dir selected by build_src_filter (+<glob> and -<glob>, in order)."""
    src_dir = ROOT / option(parser, "platformio", "src_dir")
    chosen = set()
    for sign, pattern in re.findall(r"([+-])<([^>]*)>", option(parser, env, "build_src_filter") or "+<*>"):
        pattern = pattern + "**/*" if pattern.endswith("/") else pattern
        matched = {p for p in src_dir.glob(pattern if pattern != "*" else "**/*") if p.is_file()}
        chosen = chosen | matched if sign == "+" else chosen - matched
    keep = {".c", ".cpp", ".S"}
    return sorted(str(p.relative_to(ROOT)) for p in chosen if p.suffix in keep)


def main(argv):
    if len(argv) != 3:
        raise SystemExit("usage: pio_env.py ENV OPTION | pio_env.py ENV --list")
    parser = load()
    env, name = argv[1], argv[2]
    print("\n".join(sources(parser, env)) if name == "--list" else option(parser, env, name))


if __name__ == "__main__":
    main(sys.argv)
