"""What `kiwi run` and `kiwi demo` say of a run's truth: its lines, the contact's last line and code, the track warning."""
from __future__ import annotations

import sys

# The exit status of a run that went to its end but touched an obstacle (the emulator's ground
# truth): 0 is a run without contact, 2 bad input or an error, 130 Ctrl-C (docs/host.md).
EXIT_CONTACT = 3


def _where(report) -> str:
    if report["source"] == "ground truth":
        return "ground truth"
    return f"the pose estimate ({report['source']}): no ground truth on hardware"


def report_lines(report) -> list[str]:
    """The run's account (host/eval/run_report.py) in a few indented lines."""
    lines = []
    if not report["avoidance"]:
        lines.append("  avoidance: off")
    else:
        rejoins = [d["rejoin"]["error_cm"] for d in report["detours"] if d["rejoin"]]
        n = len(report["detours"])
        text = f"  avoidance: {n} detour{'' if n == 1 else 's'}"
        if rejoins:
            text += ", rejoined " + ", ".join(f"{e:.2f}" for e in rejoins) + " cm from the track"
        stop = report["safe_stop"]
        text += (f"; safe stop at ({stop['x_m']:.2f}, {stop['y_m']:.2f}) m: {stop['reason']}" if stop
                 else "; no safe stop")
        lines.append(text)
    if report["arrived"]:
        lines.append(f"  arrived at {report['arrival_s']:.2f} s, {report['end_error_cm']:.2f} cm from the end "
                     f"({_where(report)})")
    else:
        lines.append(f"  did not arrive: {report['end_error_cm']:.2f} cm from the end, not within 3 cm "
                     f"({_where(report)}); {report['track_followed_m']:.2f} of {report['track_length_m']:.2f} m "
                     "of track followed")
    followed = report["followed_within_2cm_fraction"]
    text = (f"  within 2 cm of the track outside the detours: {100 * followed:.1f} % of the samples"
            if followed is not None else "  no sample outside a detour")
    if report["min_clearance_cm"] is not None:
        text += f"; minimum clearance {report['min_clearance_cm']:.1f} cm, {report['collisions']} collisions"
    elif report["collisions"] is not None:
        text += "; nothing in the world to touch"
    lines.append(text)
    return lines


def contact_line(command: str, report) -> str | None:
    """The last line of a run that touched an obstacle, None for one that did not (or on hardware)."""
    if not report["collisions"]:
        return None
    return (f"kiwi {command}: the robot touched an obstacle {report['collisions']} time(s), "
            f"{-report['min_clearance_cm']:.1f} cm deep at most (ground truth)")


def finish(command: str, report, as_json: bool) -> int:
    """Prints the contact line last (on stderr under --json, whose stdout is one JSON object); the exit code."""
    line = contact_line(command, report)
    if line is None:
        return 0
    sys.stdout.flush()
    print(line, file=sys.stderr if as_json else sys.stdout)
    return EXIT_CONTACT


def warn_blocked(command: str, world, path_xy, robot_radius_m: float, map_name: str, avoiding: bool) -> None:
    """One line on stderr, before the run, if the placed track runs into an obstacle of the known map
    (the robot's disc would touch it)."""
    from host.run.track_check import blocked_stretches

    blocked = blocked_stretches(world, path_xy, robot_radius_m)
    if not blocked:
        return
    first = blocked[0]
    more = f"; and {len(blocked) - 1} more" if len(blocked) > 1 else ""
    print(f"kiwi {command}: warning: the track passes through a mapped obstacle of {map_name}: {first.what}, "
          f"{first.from_m:.2f}-{first.to_m:.2f} m along the track (near ({first.at_xy_m[0]:.2f}, "
          f"{first.at_xy_m[1]:.2f}) m){more}; "
          + ("the sonars will detour where there is room" if avoiding else "without avoidance the robot will hit it"),
          file=sys.stderr)
