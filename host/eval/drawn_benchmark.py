"""The drawn-track benchmark's six sets, one world's trial (world, way-past oracle, run) and the issue's targets over the trials."""
from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

from host.planner.avoidance import AvoidancePlanner

from host.eval.drawn_runs import REJOIN_GOOD_M
from host.eval.way_past import GROWTH_M


@dataclass(frozen=True)
class TrialSet:
    name: str
    disturbance: str  # a name of host.eval.cases.DISTURBANCES
    room: bool

    @property
    def disturbed(self) -> bool:
        return self.disturbance != "none"


SETS = tuple(TrialSet(f"{floor}/{label}", disturbance, room)
             for floor, room in (("open", False), ("room", True))
             for label, disturbance in (("nominal", "none"), ("weak-40%", "combined-40%"), ("strong+40%", "combined+40%")))
CLEARANCE_TARGET_CM = 5.0
CLEARANCE_SHARE = 0.99
ARRIVE_SHARE = {False: 0.95, True: 0.90}  # by disturbed
REJOIN_SHARE = {False: 0.95, True: 0.90}  # by disturbed; the disturbed target is the room's (localized)


class CpuTimedPlanner(AvoidancePlanner):
    """The planner with each update's thread CPU time kept (the wall clock's also counts the machine's other work)."""

    def __init__(self, *args):
        super().__init__(*args)
        self.cpu_us: list[float] = []

    def update(self, *args):
        start = time.thread_time_ns()
        try:
            return super().update(*args)
        finally:
            self.cpu_us.append((time.thread_time_ns() - start) / 1e3)


def trial(trial_set: TrialSet, seed: int, directory, robot, cfg, speed_m_s: float, reach_m: float,
          planner_class=None, keep_record: bool = False) -> dict:
    """One seeded world of a set: its oracle's answer and the run's truth."""
    from host.eval.drawn_runs import drawn_run
    from host.eval.drawn_worlds import drawn_world
    from host.eval.way_past import way_past

    world = drawn_world(directory, seed, trial_set.room, robot, speed_m_s)
    way = way_past(world.track, world.circles, robot.body.radius_m + GROWTH_M, reach_m,
                   bounds=world.bounds if trial_set.room else None)
    result = drawn_run(world, trial_set.disturbance, seed, robot, cfg, speed_m_s, planner_class or CpuTimedPlanner,
                       keep_record)
    result.update(set=trial_set.name, seed=seed, kind=world.kind, obstacles=[list(c) for c in world.circles],
                  way_past=way.exists, no_way_reason=way.reason)
    if keep_record:
        result["world"] = world
    return result


def verdict(r: dict) -> tuple[float, str]:
    """How bad a trial is (higher is worse) and one line why; (0, "") for a good one."""
    faults = []
    score = 0.0
    if r["collisions"]:
        score += 1000 * r["collisions"]
        faults.append(f"{r['collisions']} contact(s)")
    if r["way_past"] and not r["arrived"]:
        score += 100
        faults.append("a way past existed, but " + (f"stopped: {r['stopped']}" if r["stopped"]
                                                    else f"ended {r['end_error_cm']:.0f} cm from the end"))
    if r["clearance_cm"] < CLEARANCE_TARGET_CM:
        score += 50 - r["clearance_cm"]
        faults.append(f"clearance {r['clearance_cm']:.1f} cm")
    if r["skipped_m"]:
        score += 30
        faults.append("skipped " + ", ".join(f"{a:.2f}-{b:.2f} m" for a, b in r["skipped_m"]))
    bad_rejoins = [e for e in r["rejoin_cm"] if e > 100 * REJOIN_GOOD_M]
    if bad_rejoins:
        score += 10 + max(bad_rejoins)
        faults.append(f"rejoins {', '.join(f'{e:.1f}' for e in bad_rejoins)} cm off")
    return score, "; ".join(faults)


def quantile(values, q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")


def set_figures(trial_set: TrialSet, results: list[dict]) -> dict:
    """A set's figures and, for each of the issue's targets, (figure, target, met)."""
    n = len(results)
    with_way = [r for r in results if r["way_past"]]
    rejoins = [e for r in results for e in r["rejoin_cm"]]
    clear = sum(r["clearance_cm"] >= CLEARANCE_TARGET_CM for r in results)
    arrived = sum(r["arrived"] for r in with_way)
    good_rejoins = sum(e <= 100 * REJOIN_GOOD_M for e in rejoins)
    skipped = sum(bool(r["skipped_m"]) for r in results)
    skipped_by_estimate = sum(bool(r["skipped_by_estimate_m"]) for r in results)
    contacts = sum(r["collisions"] > 0 for r in results)
    share = lambda k, m: k / m if m else float("nan")  # noqa: E731
    targets = {
        "0 contacts": (f"{contacts} of {n} runs", contacts == 0),
        f">= {CLEARANCE_SHARE:.0%} of runs clear >= 5 cm": (f"{share(clear, n):.1%} ({clear}/{n})",
                                                             share(clear, n) >= CLEARANCE_SHARE),
        f">= {ARRIVE_SHARE[trial_set.disturbed]:.0%} of worlds with a way past arrive":
            (f"{share(arrived, len(with_way)):.1%} ({arrived}/{len(with_way)})",
             share(arrived, len(with_way)) >= ARRIVE_SHARE[trial_set.disturbed]),
        "no track skipped outside a detour": (f"{skipped} runs skipped", skipped == 0),
    }
    if not trial_set.disturbed or trial_set.room:
        targets[f">= {REJOIN_SHARE[trial_set.disturbed]:.0%} of rejoins within 2 cm"] = (
            f"{share(good_rejoins, len(rejoins)):.1%} ({good_rejoins}/{len(rejoins)})",
            share(good_rejoins, len(rejoins)) >= REJOIN_SHARE[trial_set.disturbed])
    figures = dict(runs=n, with_way_past=len(with_way), arrived_all=sum(r["arrived"] for r in results),
                   stopped=sum(bool(r["stopped"]) for r in results), contacts=contacts,
                   min_clearance_cm=min((r["clearance_cm"] for r in results), default=float("nan")),
                   rejoins=len(rejoins), rejoins_within_2cm=good_rejoins,
                   rejoin_p95_cm=quantile(rejoins, 0.95), skipped_runs=skipped,
                   skipped_by_estimate_runs=skipped_by_estimate,
                   stopped_with_way_past=sum(bool(r["stopped"]) for r in with_way),
                   median_duration_s=statistics.median([r["duration_s"] for r in results]) if results else float("nan"))
    return dict(figures=figures, targets={k: dict(figure=f, met=bool(m)) for k, (f, m) in targets.items()})
