"""One control run, assembled from named values (spec.py) and run (assemble.py): the library entry point."""
from host.run.assemble import RunOutcome, run
from host.run.spec import CloudOptions, RunError, RunSpec

__all__ = ["CloudOptions", "RunError", "RunOutcome", "RunSpec", "run"]
