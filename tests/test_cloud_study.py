"""`kiwi study roadmap --quick` on a Dask LocalCluster: table, CSV and plot; bad options in one line."""
import csv
import math

from host.cli import main


def test_quick_study_runs_on_dask_and_writes_its_results(tmp_path, capsys):
    assert main(["study", "roadmap", "--quick", "--workers", "2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "prm_star" in out and "len/opt" in out and "8 cases" in out
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert len(rows) == 8 and {r["kind"] for r in rows} == {"prm", "prm_star"}
    for row in rows:
        assert float(row["precompute_s"]) > 0 and int(row["bytes"]) > int(row["gzip_bytes"]) > 0
        assert 0.0 <= float(row["success"]) <= 1.0
        ratio = float(row["ratio_mean"])
        assert math.isnan(ratio) or ratio >= 1.0 - 1e-6  # the optimum is a lower bound
    assert any(float(r["changed_success"]) > 0 for r in rows)
    png = (tmp_path / "roadmap_study.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_bad_scheduler_address_is_one_line(capsys):
    assert main(["study", "roadmap", "--scheduler", "localhost:8786"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("kiwi study: --scheduler localhost:8786")
