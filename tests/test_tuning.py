"""The fair search (kiwi tune), its config files, and kiwi eval's --tuned, --json and intervals."""
import json
import math
import pathlib
import random
import re
import statistics
import subprocess
import sys

import pytest
from scipy import stats

from host.control.config import _RANGES, load_controller_config
from host.eval.intervals import mean_interval, ratio_interval
from host.eval.tuning import SEARCH_SPACES, TrainingSet, base_data, case_objective, load_tuned, tune, with_values

ROOT = pathlib.Path(__file__).resolve().parents[1]
# Where each controller's own parameters are read (host/control/).
READERS = {"fapc": ["fapc.py"], "pid": ["pid.py"], "pdc": ["pdc.py"], "mpc": ["mpc.py", "mpc_qp.py"],
           "mrac": ["mrac.py"]}


def kiwi(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "host.cli", *args], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)


def test_every_search_space_is_its_controllers_own_and_within_the_config_ranges():
    data = base_data()
    sources = {c: "".join((ROOT / "host/control" / f).read_text() for f in files) for c, files in READERS.items()}
    for controller, space in SEARCH_SPACES.items():
        assert space, controller
        for key, (low, high, log, integer) in space.items():
            allowed_low, allowed_high, _ = _RANGES[key]
            assert allowed_low <= low < high <= allowed_high, key
            assert not (log and low <= 0), key
            table, _, name = key.partition(".")
            assert low <= data[table][name] <= high, f"{key}: the hand-set value is outside the search"
            assert f'"{key}"' in sources[controller], f"{key} is not read by {controller}"
            others = [c for c in READERS if c != controller and f'"{key}"' in sources[c]]
            assert others == [], f"{key} is also read by {others}: tuning it for one would move another"


def test_nothing_else_in_the_host_reads_a_searched_key():
    """Beyond the controller's own modules, the config's ranges and the search itself, only the
    cloud's gain synthesis (FAPC's reference model and the PDC's LMIs: the same controllers' own
    settings) and the cloud robot's no-adaptation switch (FAPC's rates) read a searched key."""
    allowed = {f"host/control/{f}" for files in READERS.values() for f in files} | {
        "host/control/config.py", "host/eval/tuning.py", "host/cloud/service/gains_math.py",
        "host/cloud/robot/control.py"}
    keys = {key for space in SEARCH_SPACES.values() for key in space}
    readers = {}
    for path in (ROOT / "host").rglob("*.py"):
        text, rel = path.read_text(), path.relative_to(ROOT).as_posix()
        for key in keys:
            table, _, name = key.partition(".")
            if f'"{key}"' in text or f'f"{table}.{{k}}"' in text and f'"{name}"' in text:
                readers.setdefault(rel, []).append(key)
    assert {rel: ks for rel, ks in readers.items() if rel not in allowed} == {}


def test_an_overlay_groups_its_tables_and_reads_back_exactly(tmp_path):
    from host.eval.tuned_file import tuned_text
    from host.eval.tuning import TuningResult

    hand = {"mpc.horizon_steps": 20, "mpc.move_weight": 0.02, "mrac.sigma": 0.1}
    best = {"mpc.horizon_steps": 13, "mrac.sigma": 2.5e-05, "mpc.move_weight": 0.14}  # tables interleaved
    result = TuningResult("mpc", hand, best, -0.5, -0.6, 40, failed_runs=3)
    text = tuned_text(result, TrainingSet(), "kiwi tune")
    assert text.count("[mpc]") == 1 and text.count("[mrac]") == 1
    assert "3 runs of the search failed" in text and "# hand-set 20" in text
    read = __import__("tomllib").loads(text)
    assert read["mpc"]["horizon_steps"] == 13 and isinstance(read["mpc"]["horizon_steps"], int)
    assert read["mpc"]["move_weight"] == 0.14 and read["mrac"]["sigma"] == pytest.approx(2.5e-05)


def test_the_baselines_defaults_are_their_overlays_and_fapcs_are_not():
    """config/controller.toml says its baselines' values are the search's, FAPC's hand-set."""
    defaults = load_controller_config()
    for controller in ("pid", "pdc", "mpc", "mrac"):
        cfg = load_tuned(ROOT / "config" / "tuned" / f"{controller}.toml", controller)
        assert {k: cfg[k] for k in SEARCH_SPACES[controller]} == {k: defaults[k] for k in SEARCH_SPACES[controller]}
    fapc = load_tuned(ROOT / "config" / "tuned" / "fapc.toml", "fapc")
    assert any(fapc[k] != defaults[k] for k in SEARCH_SPACES["fapc"])


def test_fapcs_variants_take_fapcs_overlay(tmp_path):
    from host.commands.eval import _config_sources

    (tmp_path / "fapc.toml").write_text("[feedback]\nke = 2.0\n")
    sources = _config_sources(["fapc-nopredict", "fapc-noadapt", "pid"], None, str(tmp_path))
    assert sources["fapc-nopredict"] == (None, str(tmp_path / "fapc.toml")) == sources["fapc-noadapt"]
    assert sources["pid"] == (None, None)


def test_eval_markdown_prints_one_seed_and_names_the_world(tmp_path):
    document = dict(world="empty", localized=False, seeds=[5], configs={"fapc": "a", "pid": "b"},
                    table=[dict(scenario="line", disturbance="none", controller=c, rms_xtrack_cm=v,
                                rms_xtrack_cm_low=None, rms_xtrack_cm_high=None) for c, v in (("fapc", 0.2), ("pid", 0.4))],
                    ratios=[dict(scenario="line", disturbance="none", ratio=0.5, ratio_low=None, ratio_high=None,
                                 best_baseline="pid")])
    (tmp_path / "eval.json").write_text(json.dumps(document))
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "eval_markdown.py"), str(tmp_path / "eval.json")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("empty, odometry alone; seeds 5-5 (1)")
    assert "| line, none | 0.20 | 0.40 | 0.50 pid |" in out.stdout
    against = subprocess.run([sys.executable, str(ROOT / "tools" / "eval_markdown.py"), str(tmp_path / "eval.json"),
                              "--against", str(tmp_path / "eval.json")], capture_output=True, text=True, timeout=60)
    assert "| fapc | 1 | 1.000 | 1.00-1.00 |" in against.stdout


def test_an_overlay_holds_only_its_controllers_keys(tmp_path):
    from host.control.config import ControllerConfigError

    overlay = tmp_path / "pid.toml"
    overlay.write_text("[pid]\nkp = 2.0\n[mpc]\nhorizon_steps = 9\n")
    with pytest.raises(ControllerConfigError, match="mpc.horizon_steps is not one of pid's tuned keys"):
        load_tuned(overlay, "pid")
    overlay.write_text("[pid]\nkp = 2.0\n")
    assert load_tuned(overlay, "pid")["pid.kp"] == 2.0
    overlay.write_text("[pid]\nkp = -1.0\n")
    with pytest.raises(ControllerConfigError, match="pid.kp = -1 is out of range"):
        load_tuned(overlay, "pid")


def test_every_tuned_overlay_of_the_repository_loads():
    for path in sorted((ROOT / "config" / "tuned").glob("*.toml")):
        cfg = load_tuned(path, path.stem)
        assert set(__import__("tomllib").loads(path.read_text()).keys()) <= {k.partition(".")[0] for k in SEARCH_SPACES[path.stem]}
        assert cfg.source.endswith(str(path))


def test_case_objective_is_the_mean_log_and_caps_a_failed_run():
    assert case_objective([1.0, math.e]) == pytest.approx(0.5)
    assert case_objective([1e9]) == pytest.approx(math.log(100.0))


class _InProcess:
    map = staticmethod(lambda f, jobs: list(map(f, jobs)))


def test_the_search_starts_from_the_hand_set_values_and_keeps_the_better():
    training = TrainingSet(("line",), ("none",), (1001,))
    seen = []
    result = tune("pdc", _InProcess(), 4, training, on_trial=lambda *a: seen.append(a))
    assert result.history[0][2] == {"pdc.decay_rate": base_data()["pdc"]["decay_rate"]}
    assert [n for _, n, _, _ in seen] == [0, 1, 2, 3]
    assert result.best_objective == min(h[1] for h in result.history) <= result.hand_set_objective
    if result.improved:
        best = min(result.history, key=lambda h: h[1])
        assert result.best == best[2]
    else:
        assert result.best == result.hand_set


def test_with_values_copies():
    data = base_data()
    out = with_values(data, {"pid.kp": 3.0})
    assert out["pid"]["kp"] == 3.0 and data["pid"]["kp"] != 3.0


def test_mean_interval_is_students_t():
    values = [0.4, 0.5, 0.45, 0.61, 0.52]
    mean, low, high = mean_interval(values)
    half = stats.t.ppf(0.975, 4) * stats.tstd(values) / math.sqrt(5)
    assert (low, high) == pytest.approx((mean - half, mean + half))
    assert mean_interval([0.3]) == (0.3, None, None)
    assert mean_interval([0.1, 5.0])[1] == 0.0  # cut at 0: an RMS error is never negative


def test_ratio_interval_holds_the_ratio_and_narrows_with_pairing():
    rng = random.Random(3)
    common = [rng.uniform(0.5, 2.0) for _ in range(12)]  # the seeds' shared difficulty
    mine = [0.5 * c * rng.uniform(0.95, 1.05) for c in common]
    ratio, low, high = ratio_interval(mine, common)
    assert low < ratio < high and 0.45 < low and high < 0.55
    shuffled = common[::-1]
    _, low_u, high_u = ratio_interval(mine, shuffled)
    assert high_u - low_u > high - low
    with pytest.raises(ValueError):
        ratio_interval([1.0], [1.0, 2.0])
    with pytest.raises(ValueError):
        ratio_interval([1.0])


def test_the_ratio_is_to_the_least_baseline_and_its_interval_carries_the_choice():
    rng = random.Random(5)
    common = [rng.uniform(0.5, 2.0) for _ in range(10)]
    mine = [0.5 * c for c in common]
    near = [c * rng.uniform(0.9, 1.1) for c in common]  # two baselines about level
    other = [c * rng.uniform(0.9, 1.1) for c in common]
    far = [3.0 * c for c in common]
    ratio, low, high = ratio_interval(mine, near, other, far)
    assert ratio == pytest.approx(statistics.fmean(mine) / min(statistics.fmean(near), statistics.fmean(other)))
    assert low < ratio < high
    # Each resample divides by its own least baseline: the statistic is the largest of the ratios.
    import numpy as np

    from host.eval.intervals import _ratio_to_least

    resamples = np.random.default_rng(1).integers(0, 10, size=(500, 10))
    pick = [np.asarray(x)[resamples] for x in (mine, near, other, far)]
    each = [pick[0].mean(axis=-1) / b.mean(axis=-1) for b in pick[1:]]
    assert np.allclose(_ratio_to_least(*pick), np.max(each, axis=0))
    assert (np.argmax(each, axis=0) == 0).any() and (np.argmax(each, axis=0) == 1).any()  # both are the least at times


def test_kiwi_tune_writes_a_config_eval_takes(tmp_path):
    tuned = tmp_path / "tuned"
    result = kiwi("tune", "--controllers", "pdc", "--trials", "3", "--scenarios", "line", "--disturbances", "none",
                  "--training-seeds", "1001", "--jobs", "1", "--out", str(tuned))
    assert result.returncode == 0, result.stderr
    text = (tuned / "pdc.toml").read_text()
    assert text.startswith("# pdc: tuned by `kiwi tune") and "Optuna TPE, 3 evaluations" in text
    objective = re.search(r"hand-set (-?\d+\.\d+), tuned (-?\d+\.\d+)", text)
    assert float(objective.group(2)) <= float(objective.group(1))
    cfg = load_tuned(tuned / "pdc.toml", "pdc")
    assert cfg["pdc.decay_rate"] == __import__("tomllib").loads(text)["pdc"]["decay_rate"]
    assert cfg["pid.kp"] == load_controller_config()["pid.kp"]
    result = kiwi("eval", "--controllers", "fapc,pdc", "--scenarios", "line", "--disturbances", "combined+40%",
                  "--seeds", "2", "--first-seed", "101", "--jobs", "1", "--world", "empty", "--tuned", str(tuned),
                  "--json", "--out", str(tmp_path / "eval"))
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["configs"] == {"fapc": "config/controller.toml", "pdc": f"config/controller.toml + {tuned / 'pdc.toml'}"}
    assert sorted(r["seed"] for r in document["results"]) == [101, 101, 102, 102]
    (ratio,) = document["ratios"]
    assert ratio["best_baseline"] == "pdc" and ratio["seeds"] == 2
    assert ratio["ratio_low"] <= ratio["ratio"] <= ratio["ratio_high"]
    rows = {r["controller"]: r for r in document["table"]}
    assert rows["pdc"]["config"] == f"config/controller.toml + {tuned / 'pdc.toml'}"
    assert rows["fapc"]["rms_xtrack_cm_low"] <= rows["fapc"]["rms_xtrack_cm"] <= rows["fapc"]["rms_xtrack_cm_high"]


@pytest.mark.parametrize("args, message", [
    (["tune", "--trials", "1"], "--trials must be 2-1000"),
    (["tune", "--training-seeds", "1,x"], "--training-seeds '1,x' must be comma-separated whole numbers"),
    (["tune", "--training-seeds", "0"], "--training-seeds must be 1 or more seeds"),
    (["tune", "--controllers", "open"], "unknown controller 'open'"),
    (["tune", "--sampler-seed", "-1"], "--sampler-seed -1 must be within 0-4294967295"),
    (["tune", "--controller-config", "/nonexistent.toml"], "/nonexistent.toml: no such file"),
    (["eval", "--tuned", "/nonexistent/tuned"], "--tuned /nonexistent/tuned: no such directory"),
])
def test_bad_tuning_input_is_one_line(args, message):
    result = kiwi(*args)
    assert result.returncode == 2 and message in result.stderr and "Traceback" not in result.stderr
