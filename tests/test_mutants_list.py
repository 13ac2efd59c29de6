"""tools/mutants.toml stays in step with the code: every mutant's snippet is in its file exactly once.

Checked here, in seconds, so that an edit to a mutated line is caught by pytest before
`make mutate-quick` (in make test) or `make mutate` meets it.
"""
import importlib.util
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _mutate():
    spec = importlib.util.spec_from_file_location("mutate", ROOT / "tools" / "mutate.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("mutate", module)  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_every_mutants_snippet_is_in_its_file_once():
    mutants = _mutate().load()
    assert len(mutants) >= 28
    counts = {m.id: (ROOT / m.file).read_text(encoding="utf-8").count(m.find) for m in mutants}
    assert {i: n for i, n in counts.items() if n != 1} == {}
    assert all(m.find != m.replace for m in mutants)
