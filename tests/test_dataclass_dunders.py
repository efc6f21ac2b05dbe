"""The dataclasses that write out their own __init__, __eq__, __hash__ or __reduce__ (so that the
compiled modules run them as C, or pickle at all: steakhouse/_native.py) still do exactly what
the dataclass would, field by field: adding a field without adding it to each of them fails here.

Checked on the pure-Python sources (the compiled classes carry no Python code to inspect and
refuse the test's sentinel values), so under a compiled build the check runs in a child
interpreter with STEAKHOUSE_PURE=1.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import os
import pkgutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import steakhouse
from steakhouse import _native

ENGINE = ("domain", "perception", "agents", "sim", "envs")
DUNDERS = ("__init__", "__eq__", "__hash__", "__reduce__")
REPO = Path(__file__).resolve().parents[1]


def _handwritten(cls: type, name: str) -> bool:
    fn = cls.__dict__.get(name)
    code = getattr(fn, "__code__", None)
    # The dataclass module generates its methods with exec (file "<string>"); ours have a file.
    return code is not None and code.co_filename != "<string>"


def classes_with_handwritten_dunders() -> dict[type, tuple[str, ...]]:
    found: dict[type, tuple[str, ...]] = {}
    for part in ENGINE:
        package = importlib.import_module(f"steakhouse.{part}")
        names = [package.__name__] + [
            m.name for m in pkgutil.walk_packages(package.__path__, prefix=package.__name__ + ".")
        ]
        for name in names:
            module = importlib.import_module(name)
            for cls in vars(module).values():
                if inspect.isclass(cls) and cls.__module__ == name and dataclasses.is_dataclass(cls):
                    written = tuple(d for d in DUNDERS if _handwritten(cls, d))
                    if written:
                        found[cls] = written
    return found


class _Token:
    """A distinct, hashable field value (equal only to itself)."""

    def __init__(self, label: str) -> None:
        self.label = label

    def __repr__(self) -> str:
        return f"<{self.label}>"


def _tokens(cls: type, tag: str) -> dict[str, Any]:
    return {f.name: _Token(f"{tag}.{f.name}") for f in dataclasses.fields(cls) if f.init}


def _build(cls: type, values: dict[str, Any]) -> Any:
    """An instance holding `values`, without running __post_init__ (it may compute from real
    values): object.__new__ and the frozen-safe setattr, as the dataclass's __init__ would."""
    obj = object.__new__(cls)
    for name, value in values.items():
        object.__setattr__(obj, name, value)
    return obj


def check_init(cls: type) -> None:
    fields = [f for f in dataclasses.fields(cls) if f.init]
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    assert [p.name for p in params] == [f.name for f in fields], f"{cls.__name__}.__init__ parameters"
    for p, f in zip(params, fields, strict=True):
        default = f.default if f.default is not dataclasses.MISSING else inspect.Parameter.empty
        assert p.default == default, f"{cls.__name__}.__init__ default of {f.name}"
    values = _tokens(cls, "init")
    obj = cls(**values)
    for name, value in values.items():
        assert getattr(obj, name) is value, f"{cls.__name__}.__init__ does not set {name}"


def check_eq_hash(cls: type, written: tuple[str, ...]) -> None:
    compared = [f.name for f in dataclasses.fields(cls) if f.compare]
    values = _tokens(cls, "eq")
    a, b = _build(cls, values), _build(cls, dict(values))
    if "__eq__" in written:
        assert a == b
        for name in compared:
            other = _build(cls, values | {name: _Token(f"other.{name}")})
            assert a != other, f"{cls.__name__}.__eq__ ignores {name}"
    if "__hash__" in written:
        assert hash(a) == hash(tuple(getattr(a, n) for n in compared)), f"{cls.__name__}.__hash__ fields"


def check_reduce(cls: type) -> None:
    values = _tokens(cls, "reduce")
    func, args = _build(cls, values).__reduce__()[:2]
    assert func is cls, f"{cls.__name__}.__reduce__ does not rebuild by the constructor"
    expected = [values[f.name] for f in dataclasses.fields(cls) if f.init]
    assert len(args) == len(expected) and all(x is y for x, y in zip(args, expected, strict=True)), (
        f"{cls.__name__}.__reduce__ must pass every init field, in order"
    )


# Kitchen pickles as the factory call that builds it (agents/context.py): checked by behaviour
# in tests/test_pickling.py, not field by field.
BY_FACTORY = {"Kitchen"}


def check_all() -> int:
    found = classes_with_handwritten_dunders()
    assert len(found) >= 7, sorted(c.__name__ for c in found)  # the compiled state classes at least
    for cls, written in found.items():
        if "__init__" in written:
            check_init(cls)
        check_eq_hash(cls, written)
        if "__reduce__" in written and cls.__name__ not in BY_FACTORY:
            check_reduce(cls)
    return len(found)


def test_every_handwritten_dunder_matches_the_dataclass_fields() -> None:
    if _native.mode() == "pure":
        check_all()
        return
    env = os.environ | {"STEAKHOUSE_PURE": "1", "PYTHONPATH": str(Path(steakhouse.__file__).parents[1])}
    done = subprocess.run([sys.executable, __file__], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_the_check_catches_a_forgotten_field() -> None:
    @dataclasses.dataclass(frozen=True)
    class Forgot:
        a: int
        b: int

        def __eq__(self, other: object) -> bool:
            return isinstance(other, Forgot) and self.a == other.a  # b forgotten

        def __hash__(self) -> int:
            return hash((self.a,))

        def __reduce__(self) -> tuple[type[Forgot], tuple[int]]:
            return (Forgot, (self.a,))

    for check in (lambda: check_eq_hash(Forgot, ("__eq__",)), lambda: check_eq_hash(Forgot, ("__hash__",))):
        try:
            check()
        except AssertionError:
            continue
        raise AssertionError("a forgotten field passed the check")
    try:
        check_reduce(Forgot)
    except AssertionError:
        return
    raise AssertionError("a forgotten field passed the reduce check")


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    print(f"{check_all()} classes checked")
