"""Checks and writers shared by the subcommands (not a subcommand itself)."""

from __future__ import annotations

import json
from pathlib import Path

from limbtwin._toml import FileFormatError, atomic_write_text


def output_directory(value: str) -> Path:
    """The ``--out`` directory; refuse a path that exists and is not a directory."""
    out = Path(value)
    if out.exists() and not out.is_dir():
        raise FileFormatError("--out", f"{out} exists and is not a directory")
    return out


def check_solver_flags(args) -> None:
    """``--starts`` (>= 1) and ``--seed`` (>= 0), when given."""
    if args.starts is not None and args.starts < 1:
        raise FileFormatError("--starts", f"must be >= 1, got {args.starts}")
    if args.seed is not None and args.seed < 0:
        raise FileFormatError("--seed", f"must be >= 0, got {args.seed}")


def write_json(path: Path, document) -> None:
    """Indented JSON, written atomically (non-finite numbers as NaN/Infinity, as Python reads)."""
    atomic_write_text(path, json.dumps(document, indent=2, allow_nan=True) + "\n")
