"""Leg validation, leg files and the coefficients CLI's handling of bad input."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from leg_factory import SYS_H

from limbtwin import FileFormatError, Leg, LegError, read_leg
from limbtwin.cli import main
from limbtwin.leg import PARAMETER_NAMES

VALID = SYS_H.to_dict()


@pytest.mark.parametrize(
    ("changes", "parameter", "fragment"),
    [
        ({"m1a": math.nan}, "m1a", "finite"),
        ({"l2": math.inf}, "l2", "finite"),
        ({"m2b": -0.1}, "m2b", "mass must be >= 0"),
        ({"l1a": -0.01}, "l1a", "length must be >= 0"),
        ({"l1": 0.0, "l1a": 0.0, "l1b": 0.0}, "l1", "> 0"),
        ({"l2": 0.0, "l2a": 0.0, "l2b": 0.0}, "l2", "> 0"),
        ({"l1a": 0.4, "l1b": 0.3}, "l1a + l1b", "<= l1"),
        ({"l2a": 0.3, "l2b": 0.25}, "l2a + l2b", "<= l2"),
        ({"m1b": "heavy"}, "m1b", "number"),
        ({"m1b": True}, "m1b", "number"),
    ],
)
def test_invalid_legs_are_refused_naming_the_parameter(changes, parameter, fragment):
    with pytest.raises(LegError) as info:
        Leg(**{**VALID, **changes})
    assert info.value.parameter == parameter
    assert fragment in str(info.value)
    assert str(info.value).startswith(parameter)


def test_masses_on_the_joint_and_tip_are_valid():
    leg = Leg(**{**VALID, "l1a": 0.0, "l1b": 0.6, "l2a": 0.0, "l2b": 0.5, "m1a": 0.0})
    assert leg.l1a + leg.l1b == leg.l1


def test_vector_round_trip_and_immutability():
    leg = Leg.from_vector(SYS_H.to_vector())
    assert leg == SYS_H
    assert list(SYS_H.to_dict()) == list(PARAMETER_NAMES)
    with pytest.raises(AttributeError):
        leg.m1a = 1.0  # type: ignore[misc]
    assert isinstance(Leg(**{**VALID, "m1a": np.float32(4)}).m1a, float)


def test_toml_round_trip(tmp_path):
    path = tmp_path / "leg.toml"
    SYS_H.to_toml(path, name="Sys H")
    assert Leg.from_toml(path) == SYS_H
    assert read_leg(path) == SYS_H
    assert not list(tmp_path.glob(".*.tmp")), "atomic write left a temporary file"


def _write(tmp_path, text):
    path = tmp_path / "leg.toml"
    path.write_text(text)
    return path


def _leg_table(**changes):
    values = {**VALID, **changes}
    return "[leg]\n" + "\n".join(f"{k} = {v!r}" for k, v in values.items() if v is not None) + "\n"


@pytest.mark.parametrize(
    ("text", "key", "fragment"),
    [
        (_leg_table() + "m3 = 1.0\n", "leg.m3", "unknown parameter"),
        (_leg_table(m2b=None), "leg.m2b", "missing"),
        (_leg_table(m1a=-1.0), "leg.m1a", ">= 0"),
        (_leg_table(l1a=0.5), "leg.l1a + l1b", "<= l1"),
        ("[legs]\nm1a = 1\n", "legs", "unknown key"),
        ("name = 'x'\n", "leg", "missing [leg]"),
        ("[leg\n", "(syntax)", "not valid TOML"),
    ],
)
def test_bad_leg_files_name_file_key_and_rule(tmp_path, text, key, fragment):
    path = _write(tmp_path, text)
    with pytest.raises(FileFormatError) as info:
        Leg.from_toml(path)
    assert info.value.key == key
    assert info.value.path == path
    assert fragment in str(info.value)


def test_problem_file_reference_is_read_as_a_leg(tmp_path):
    path = tmp_path / "problem.toml"
    path.write_text(_leg_table().replace("[leg]", "[reference]"))
    assert read_leg(path) == SYS_H


def test_cli_bad_leg_file_exits_2_with_one_line(tmp_path, capsys):
    path = _write(tmp_path, _leg_table(l2b=0.45))
    assert main(["coefficients", str(path)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert str(path) in lines[0] and "leg.l2a + l2b" in lines[0] and "<= l2" in lines[0]
    assert captured.out == ""


def test_cli_bad_leg_file_has_no_traceback_in_a_real_process(tmp_path):
    path = _write(tmp_path, _leg_table(m1a=math.nan))
    result = subprocess.run(
        [sys.executable, "-m", "limbtwin", "coefficients", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "leg.m1a" in result.stderr and "finite" in result.stderr


def test_cli_json_prints_the_eight_coefficients(capsys):
    assert main(["coefficients", "problems/sys_h.toml", "--json"]) == 0
    values = json.loads(capsys.readouterr().out)
    assert list(values) == ["a", "b", "d", "e", "f", "h", "k", "s"]
