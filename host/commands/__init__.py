"""Subcommands of the kiwi CLI: each module offers add_parser(subparsers) and run(args) -> int."""


class CliError(Exception):
    """A bad command-line value; the CLI prints `kiwi: <message>` and exits with status 2."""
