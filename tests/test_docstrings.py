"""Every public function and class documents every parameter (numpydoc), and every
dataclass with an ``Attributes`` section documents exactly its fields.

In the manner of python-control's ``control/tests/docstrings_test.py``: the
public names are those in the ``__all__`` of every public module of the package;
each docstring is parsed with numpydoc, and each parameter of the signature must
appear in its ``Parameters`` (or ``Other Parameters``) section. The doctests
themselves run through ``--doctest-modules`` (pyproject.toml). A dataclass
(a result) documents its fields as ``Attributes`` instead: the names there are the
fields, every one, and otherwise only properties.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import pkgutil

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

import hlddc_opt

#: (qualified name, parameter) pairs exempt from the check, with the reason.
SKIP: dict[str, str] = {}


def _public_modules() -> list[str]:
    names = ["hlddc_opt"]
    for info in pkgutil.walk_packages(hlddc_opt.__path__, "hlddc_opt."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def _public_objects() -> list[tuple[str, object]]:
    seen: dict[int, str] = {}
    out = []
    for modname in _public_modules():
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", "").split(".")[0] != "hlddc_opt":
                continue
            if id(obj) in seen:
                continue
            seen[id(obj)] = f"{obj.__module__}.{obj.__qualname__}"
            out.append((seen[id(obj)], obj))
    return sorted(out, key=lambda x: x[0])


def _signature_parameters(obj: object) -> list[str]:
    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    names = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            names.append("*" + p.name)
        elif p.kind is inspect.Parameter.VAR_KEYWORD:
            names.append("**" + p.name)
        else:
            names.append(p.name)
    return names


def _documented(doc) -> set[str]:
    out = set()
    for section in ("Parameters", "Other Parameters"):
        for param in doc[section]:
            for name in param.name.split(","):
                out.add(name.strip())
    return out


OBJECTS = _public_objects()


def test_there_are_public_objects():
    assert len(OBJECTS) > 40


@pytest.mark.parametrize(("qualname", "obj"), OBJECTS, ids=[q for q, _ in OBJECTS])
def test_every_parameter_is_documented(qualname, obj):
    if inspect.isclass(obj):
        if obj.__init__ is object.__init__ or issubclass(obj, BaseException):
            return
        if dataclasses.is_dataclass(obj) and _attributes(obj):
            return  # a result dataclass documents its fields as Attributes (test below)
        if "__init__" not in vars(obj):
            # an inherited constructor is documented by the class that defines it
            owner = next(c for c in obj.__mro__ if "__init__" in vars(c))
            if owner.__module__.split(".")[0] == "hlddc_opt":
                obj = owner
        doc = ClassDoc(obj, config={"show_class_members": False})
    else:
        doc = FunctionDoc(obj)
    params = [p for p in _signature_parameters(obj) if f"{qualname}:{p}" not in SKIP]
    assert obj.__doc__, f"{qualname} has no docstring"
    if not params:
        return
    missing = [
        p for p in params if p.lstrip("*") not in _documented(doc) and p not in _documented(doc)
    ]
    assert not missing, f"{qualname}: parameters not documented: {missing}"


# ------------------------------------------------------------ dataclass Attributes
def _attributes(cls: type) -> list[str]:
    """The names of the numpydoc ``Attributes`` section of ``cls`` (``a, b : float``
    counts two)."""
    doc = ClassDoc(cls, config={"show_class_members": False})
    return [n.strip() for a in doc["Attributes"] for n in a.name.split(",")]


def _documented_dataclasses() -> list[tuple[str, type]]:
    """Every dataclass defined in the package, private modules included, whose
    docstring has an ``Attributes`` section."""
    names = ["hlddc_opt"]
    names += [i.name for i in pkgutil.walk_packages(hlddc_opt.__path__, "hlddc_opt.")]
    out = {}
    for modname in names:
        for obj in vars(importlib.import_module(modname)).values():
            ours = inspect.isclass(obj) and obj.__module__ == modname
            if ours and dataclasses.is_dataclass(obj) and _attributes(obj):
                out[f"{modname}.{obj.__qualname__}"] = obj
    return sorted(out.items())


DATACLASSES = _documented_dataclasses()


def test_the_result_dataclasses_are_found():
    found = {q.rsplit(".", 1)[1] for q, _ in DATACLASSES}
    assert len(found) > 40
    assert {"DesignResult", "LoopCheck", "Margins", "Evaluation", "SweepRow"} <= found


@pytest.mark.parametrize(("qualname", "cls"), DATACLASSES, ids=[q for q, _ in DATACLASSES])
def test_attributes_are_the_fields(qualname, cls):
    """No field undocumented, no documented name that is neither a field nor a property."""
    fields = [f.name for f in dataclasses.fields(cls)]
    properties = {
        name
        for klass in cls.__mro__
        for name, value in vars(klass).items()
        if isinstance(value, (property, functools.cached_property))
    }
    documented = _attributes(cls)
    assert len(documented) == len(set(documented)), f"{qualname}: documented twice"
    undocumented = [f for f in fields if f not in documented]
    assert not undocumented, f"{qualname}: fields missing from Attributes: {undocumented}"
    unknown = [n for n in documented if n not in fields and n not in properties]
    assert not unknown, f"{qualname}: Attributes that are no field or property: {unknown}"
