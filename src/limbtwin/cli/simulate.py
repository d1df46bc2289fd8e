"""``limbtwin simulate LEG.toml [SCENARIO.toml] --out DIR``: simulate a leg's swing.

LEG.toml is a leg file (``[leg]``) or a problem file (its ``[reference]`` leg); the scenario
comes from SCENARIO.toml, or, when it is left out, from the first file's ``[scenario]``
table (a problem file may stand for both).  Writes ``DIR/trajectory.csv``,
``DIR/events.json``, ``DIR/summary.json`` and ``DIR/trajectory.png``.  Exit codes: 0
simulated, 1 the simulation stopped early (event limit, integrator failure), 2 bad input.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

from limbtwin._toml import FileFormatError, atomic_write_bytes, read_toml
from limbtwin.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from limbtwin.cli._common import output_directory
from limbtwin.leg import read_leg
from limbtwin.scenario import Scenario


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "simulate",
        help="simulate a leg's swing (knee lock, wall impacts) and plot it",
        description="Simulate a leg (leg file, or a problem file's [reference] leg) in a "
        "scenario (a scenario file, or the first file's [scenario] table) with the hybrid "
        "simulator, and write trajectory.csv, events.json, summary.json and trajectory.png "
        "into DIR.",
    )
    parser.add_argument("leg", metavar="LEG.toml", help="leg file or problem file")
    parser.add_argument(
        "scenario",
        metavar="SCENARIO.toml",
        nargs="?",
        default=None,
        help="scenario file (default: the [scenario] table of LEG.toml)",
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--rtol", type=float, default=1e-10, help="relative tolerance [1e-10]")
    parser.add_argument("--atol", type=float, default=1e-12, help="absolute tolerance [1e-12]")
    parser.add_argument(
        "--max-events", type=int, default=1000, metavar="N", help="stop after N events [1000]"
    )
    parser.set_defaults(run=run)


def read_inputs(leg_path: str, scenario_path: str | None):
    """The leg and the scenario named on a command line (see the module docstring)."""
    leg = read_leg(leg_path)
    source = scenario_path if scenario_path is not None else leg_path
    if scenario_path is None and "scenario" not in read_toml(leg_path):
        raise FileFormatError(
            "scenario", "no [scenario] table: give a scenario file as the second argument"
        ).in_file(leg_path)
    return leg, Scenario.from_toml(source)


def check_options(args) -> None:
    for name in ("rtol", "atol"):
        value = getattr(args, name)
        if not 0 < value < 1:
            raise FileFormatError(f"--{name}", f"must lie in (0, 1), got {value!r}")
    if args.max_events < 1:
        raise FileFormatError("--max-events", f"must be >= 1, got {args.max_events}")


def run(args) -> int:
    from limbtwin.plotting.trajectory import plot_trajectories
    from limbtwin.simulation import simulate

    leg, scenario = read_inputs(args.leg, args.scenario)
    check_options(args)
    out = output_directory(args.out)
    try:
        trajectory = simulate(
            leg, scenario, rtol=args.rtol, atol=args.atol, max_events=args.max_events
        )
    except ValueError as err:  # the scenario does not fit the leg
        print(f"limbtwin simulate: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    trajectory.to_csv(out / "trajectory.csv")
    trajectory.events_to_json(out / "events.json")
    trajectory.summary_to_json(out / "summary.json")
    figure = plot_trajectories([trajectory], [Path(args.leg).stem])
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120)
    atomic_write_bytes(out / "trajectory.png", buffer.getvalue())
    summary = trajectory.summary()
    counts = ", ".join(f"{n} {k}" for k, n in summary["event_counts"].items()) or "no events"
    print(f"{trajectory.status}: {trajectory.message}")
    print(
        f"events: {counts}; energy {summary['energy_initial']:.6g} -> "
        f"{summary['energy_final']:.6g} J; {trajectory.stats['wall_time_s'] * 1e3:.1f} ms"
    )
    print(
        f"wrote {out / 'trajectory.csv'}, {out / 'events.json'}, {out / 'summary.json'}, "
        f"{out / 'trajectory.png'}"
    )
    if not trajectory.success:
        print(f"limbtwin simulate: {trajectory.message}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
