"""The shared scene-table checks: bounds, types and one-line messages that name the key."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from confcheck import Table, check_number, is_number


class Bad(ValueError):
    pass


def test_numbers_and_their_bounds():
    t = Table({"a": 2, "b": 0.0, "c": True, "d": math.inf, "e": "1"}, "physics", Bad)
    assert t.number("a", 0.0, 0.0, 5.0) == 2.0 and isinstance(t.number("a", 0), float)
    assert t.number("missing", 0.25, 0.0, 1.0) == 0.25
    for key, lo, hi, lo_open, words in [("b", 0.0, None, True, "> 0.0"), ("a", None, 1.0, False, "<= 1.0"),
                                        ("a", 3.0, 4.0, False, "in [3.0, 4.0]"),
                                        ("b", 0.0, 1.0, True, "in (0.0, 1.0]"), ("c", None, None, False, ""),
                                        ("d", None, None, False, ""), ("e", None, None, False, "")]:
        with pytest.raises(Bad) as e:
            t.number(key, 0.0, lo, hi, lo_open=lo_open)
        assert str(e.value) == f"physics.{key}: expected a number{' ' + words if words else ''}, got " \
                               f"{t.data[key]!r}"
    assert not is_number(True) and not is_number(math.nan) and is_number(3)
    assert check_number(1, "x", 0, 1) == 1.0


def test_other_kinds():
    t = Table({"n": 3, "v": [1, 2, 3], "p": [2, 1], "c": "tait", "f": 1, "s": "", "k": 1.5}, "t", Bad)
    assert t.integer("n", 0, 1, 4) == 3 and t.vector("v", None) == (1.0, 2.0, 3.0)
    assert t.choice("c", "linear", ("linear", "tait")) == "tait" and t.text("s", "x") == ""
    cases = [(lambda: t.integer("k", 0, 0, 9), "t.k: expected an integer in [0, 9]"),
             (lambda: t.integer("n", 0, 5), "t.n: expected an integer >= 5"),
             (lambda: t.vector("v", None, 2), "t.v: expected a list of 2 numbers"),
             (lambda: t.pair("p", None), "t.p: expected [min, max] with min < max"),
             (lambda: t.choice("c", "x", ("a", "b")), "t.c: expected one of a, b"),
             (lambda: t.flag("f", False), "t.f: expected true or false"),
             (lambda: t.text("s", "x", empty=False), "t.s: expected a non-empty string"),
             (lambda: t.known({"n"}), "t.v: unknown key (known: n)"),
             (lambda: Table(5, "render", Bad), "render: expected a table"),
             (lambda: Table.of({"render": []}, "render", Bad), "render: expected a table")]
    for call, msg in cases:
        with pytest.raises(Bad) as e:
            call()
        assert str(e.value).startswith(msg) and "\n" not in str(e.value), str(e.value)


def test_imports_nothing_but_the_standard_library():
    code = ("import sys; before = set(sys.modules); import confcheck\n"
            "new = {m.split('.')[0] for m in set(sys.modules) - before} - {'confcheck'}\n"
            "assert new <= set(sys.stdlib_module_names), new")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1])
