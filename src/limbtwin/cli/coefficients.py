"""``limbtwin coefficients LEG.toml [--json]``: the eight coefficients of a leg."""

from __future__ import annotations

import json

from limbtwin.coefficients import COEFFICIENT_NAMES, DESCRIPTIONS, Coefficients
from limbtwin.leg import read_leg


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "coefficients",
        help="print the eight biomechanical coefficients of a leg",
        description="Print the coefficients a, b, d, e, f, h, k, s of a leg file ([leg]) or "
        "of a problem file's [reference] leg.",
    )
    parser.add_argument("leg", metavar="LEG.toml", help="leg file or problem file")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args) -> int:
    coefficients = Coefficients.of(read_leg(args.leg))
    if args.json:
        # 12 significant digits: exact to far below any physical meaning, and free of
        # binary round-off noise such as 0.15500000000000003.
        print(json.dumps({n: float(f"{v:.12g}") for n, v in coefficients.to_dict().items()}))
        return 0
    print(f"{'coef':<5} {'value':>12}  meaning")
    for name in COEFFICIENT_NAMES:
        print(f"{name:<5} {coefficients[name]:>12.6g}  {DESCRIPTIONS[name]}")
    return 0
