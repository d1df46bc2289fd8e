"""``limbtwin compare LEG_A.toml LEG_B.toml SCENARIO.toml [--json]``: do two legs swing and
load alike?

Both legs (leg files or problem files' ``[reference]`` legs) are simulated in the scenario
(a scenario file or a problem file's ``[scenario]``) and compared on their common output
times (see :mod:`limbtwin.comparison`).  Exit codes: 0 compared, 1 a simulation stopped
early, 2 bad input.
"""

from __future__ import annotations

import json
import sys

from limbtwin._toml import FileFormatError
from limbtwin.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from limbtwin.leg import read_leg
from limbtwin.scenario import Scenario


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="simulate two legs in one scenario and compare their motion and joint forces",
        description="Simulate LEG_A and LEG_B (leg files or problem files) in SCENARIO and "
        "print the largest differences of angles, rates, accelerations and hip and knee "
        "forces, and whether the event sequences agree.",
    )
    parser.add_argument("leg_a", metavar="LEG_A.toml", help="first leg (the reference)")
    parser.add_argument("leg_b", metavar="LEG_B.toml", help="second leg")
    parser.add_argument("scenario", metavar="SCENARIO.toml", help="scenario or problem file")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--rtol", type=float, default=1e-10, help="relative tolerance [1e-10]")
    parser.add_argument("--atol", type=float, default=1e-12, help="absolute tolerance [1e-12]")
    parser.set_defaults(run=run)


def run(args) -> int:
    from limbtwin.comparison import compare
    from limbtwin.simulation import simulate

    leg_a, leg_b = read_leg(args.leg_a), read_leg(args.leg_b)
    scenario = Scenario.from_toml(args.scenario)
    for name in ("rtol", "atol"):
        value = getattr(args, name)
        if not 0 < value < 1:
            raise FileFormatError(f"--{name}", f"must lie in (0, 1), got {value!r}")
    try:
        a = simulate(leg_a, scenario, rtol=args.rtol, atol=args.atol)
        b = simulate(leg_b, scenario, rtol=args.rtol, atol=args.atol)
    except ValueError as err:  # the scenario does not fit a leg
        print(f"limbtwin compare: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    comparison = compare(a, b)
    if args.json:
        document = comparison.to_dict()
        document["status"] = {"a": a.status, "b": b.status}
        print(json.dumps(document))
    else:
        rows = [
            ("max |dtheta|", comparison.max_abs_dtheta, "rad"),
            ("max |domega|", comparison.max_abs_domega, "rad/s"),
            ("max |dalpha|", comparison.max_abs_dalpha, "rad/s^2"),
            ("max |dF_hip|", comparison.max_abs_dF_hip, "N"),
            ("max |dF_knee|", comparison.max_abs_dF_knee, "N"),
            ("max event |dt|", comparison.max_event_dt, "s"),
        ]
        print(f"A: {args.leg_a} ({a.status}, {len(a.events)} events)")
        print(f"B: {args.leg_b} ({b.status}, {len(b.events)} events)")
        for name, value, unit in rows:
            print(f"{name:<15} {value:>12.3e} {unit}")
        print(f"{'events agree':<15} {'yes' if comparison.events_agree else 'NO':>12}")
        print(comparison.message)
    if not (a.success and b.success):
        failed = a if not a.success else b
        print(f"limbtwin compare: a simulation stopped early: {failed.message}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
