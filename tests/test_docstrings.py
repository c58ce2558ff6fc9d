"""numpydoc sections on every public callable of fxtsym (in the spirit of python-control's docstrings_test.py).

What is public: the names in the ``__all__`` of every public module (no path component starting with
``_``), or, for a public module without ``__all__``, the functions and classes it defines whose names
do not start with ``_``. A name re-exported from a private module (``fxtsym.config._gains.Gains`` via
``fxtsym.config.__all__``) is checked, and reported, under the module that defines it, because that is
the file to edit.

What is required, per callable (numpydoc's own parser, :class:`numpydoc.docscrape.NumpyDocString`):

* a summary line, and a docstring numpydoc parses without warnings (a misspelt ``Return`` header is
  an "Unknown section" and would otherwise silently drop the section);
* functions and methods whose signature has parameters (``self``/``cls`` aside): a ``Parameters`` (or
  ``Other Parameters``) section naming every parameter (``*args``/``**kwargs`` as ``*args``/``args``)
  and no name that is not in the signature (unless the function takes ``**kwargs``);
* functions and methods that return something (a return annotation other than ``None``, or a
  ``return <value>`` in their own body) or yield: a ``Returns`` or ``Yields`` section;
* classes: the summary, and the ``__init__``/``__new__`` parameters documented in the class docstring
  (``Parameters``); a dataclass/NamedTuple field counts as documented when a string literal follows it
  in the class body (do-mpc style attribute docstring) or it is listed under ``Attributes``;
* properties: a summary line only. Dunder methods are not checked (``__init__`` is the class's).

``python tests/test_docstrings.py [PATH]`` prints (or writes to PATH) the per-module list of what is
missing.
"""
from __future__ import annotations

import ast
import dataclasses
import enum
import functools
import importlib
import importlib.util
import inspect
import sys
import textwrap
import types
import typing
import warnings
from pathlib import Path

import pytest
from numpydoc.docscrape import NumpyDocString

#: the packages whose public API is checked: the engine, and the paper's plugin (``derivations/``)
PACKAGES = ("fxtsym", "fxtsym_fxttviblf")

#: ``"module.qualname" -> why`` for callables that cannot carry numpydoc sections. Keep this small:
#: an exemption is a hole in the check, and every entry must name an existing public callable (a test
#: fails on stale entries) and say why.
EXEMPT: dict[str, str] = {}
MAX_EXEMPT = 5

_NONE_ANNOTATIONS = (None, type(None), "None", typing.NoReturn, "NoReturn", "typing.NoReturn")


# ----------------------------------------------------------------------------------------------- discovery
def discover_modules(package: str) -> list[str]:
    """Dotted names of every module of ``package`` (files under directories that have ``__init__.py``).

    Parameters
    ----------
    package : str
        Importable top-level package name.

    Returns
    -------
    list of str
        Sorted module names, the package itself first.
    """
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"package {package!r} is not importable")
    root = Path(next(iter(spec.submodule_search_locations)))
    names = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        # a directory without __init__.py is not a package we ship (templates, or a package being created)
        if not all((root.joinpath(*rel.parts[:k]) / "__init__.py").is_file() for k in range(1, len(rel.parts))):
            continue
        parts = [package, *rel.with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        if parts[-1] == "__main__":  # importing it would run the CLI
            continue
        names.append(".".join(parts))
    return sorted(names, key=lambda n: (n != package, n))


def _is_public_module(name: str) -> bool:
    return not any(part.startswith("_") for part in name.split("."))


def _in_packages(obj) -> bool:
    mod = getattr(obj, "__module__", None) or ""
    return any(mod == p or mod.startswith(p + ".") for p in PACKAGES)


def _is_function(obj) -> bool:
    # unwrap so that functools.wraps / lru_cache wrappers count as the function they wrap
    return inspect.isfunction(inspect.unwrap(obj)) if callable(obj) else False


def import_modules(names):
    """Import every module, keeping the failures.

    Parameters
    ----------
    names : iterable of str
        Dotted module names.

    Returns
    -------
    modules : dict
        ``name -> module`` of those that imported.
    errors : dict
        ``name -> "ExceptionType: message"`` of those that did not.
    """
    modules, errors = {}, {}
    for name in names:
        try:
            modules[name] = importlib.import_module(name)
        except Exception as exc:  # noqa: BLE001 - a broken module is reported, not a collection crash
            errors[name] = f"{type(exc).__name__}: {exc}"
    return modules, errors


def public_items(modules) -> dict:
    """Every public function, class, method and property, grouped by the module that defines it.

    Parameters
    ----------
    modules : dict
        ``name -> module`` as returned by :func:`import_modules`.

    Returns
    -------
    dict
        ``defining module name -> {qualname: (kind, object)}`` with ``kind`` one of ``"function"``,
        ``"class"``, ``"method"``, ``"staticmethod"``, ``"classmethod"``, ``"property"``.
    """
    exported = {}
    for name, mod in modules.items():
        if not _is_public_module(name):
            continue
        if hasattr(mod, "__all__"):
            objs = [getattr(mod, n) for n in mod.__all__ if hasattr(mod, n)]
        else:  # without __all__, only what the module itself defines is its API
            objs = [o for n, o in vars(mod).items() if not n.startswith("_") and getattr(o, "__module__", None) == name]
        for obj in objs:
            if (inspect.isclass(obj) or _is_function(obj)) and _in_packages(obj):
                exported[id(obj)] = obj
    out: dict = {}
    seen = set()

    def add(owner_module, qualname, kind, obj):
        out.setdefault(owner_module, {})[qualname] = (kind, obj)

    for obj in exported.values():
        if not inspect.isclass(obj):
            add(obj.__module__, obj.__qualname__, "function", obj)
            continue
        add(obj.__module__, obj.__qualname__, "class", obj)
        # methods inherited from a (possibly private) base defined here are part of the public class
        for klass in obj.__mro__:
            if not _in_packages(klass) or id(klass) in seen:
                continue
            seen.add(id(klass))
            for mname, raw in vars(klass).items():
                if mname.startswith("_"):
                    continue
                kind = _member_kind(raw)
                if kind:
                    add(klass.__module__, f"{klass.__qualname__}.{mname}", kind, raw)
    return out


def _member_kind(raw):
    if isinstance(raw, staticmethod):
        return "staticmethod"
    if isinstance(raw, classmethod):
        return "classmethod"
    if isinstance(raw, (property, functools.cached_property)):
        return "property"
    if _is_function(raw):
        return "method"
    return None


# ------------------------------------------------------------------------------------------------ checks
def _parse(doc: str | None) -> tuple[NumpyDocString | None, list[str]]:
    if not doc or not doc.strip():
        return None, ["no docstring"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            nd = NumpyDocString(inspect.cleandoc(doc))
        except Exception as exc:  # noqa: BLE001 - numpydoc raises ValueError and others on malformed sections
            return None, [f"numpydoc cannot parse the docstring: {exc}"]
    problems = [f"numpydoc: {w.message}" for w in caught]
    if not " ".join(nd["Summary"]).strip():
        problems.append("no summary line")
    return nd, problems


def _documented_names(nd: NumpyDocString, sections=("Parameters", "Other Parameters")) -> set:
    names = set()
    for section in sections:
        for par in nd[section]:
            for part in par.name.split(","):
                part = part.replace("\\", "").strip()
                if part:
                    names.add(part)
    return names


def _own_nodes(fn_node):
    """AST nodes of a function's own body (not of nested functions, lambdas or classes)."""
    stack = list(fn_node.body)
    while stack:
        node = stack.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            stack.extend(ast.iter_child_nodes(node))


def _return_reason(func) -> tuple[str | None, bool]:
    """(why the function must document a return value, or None; whether it is a generator)."""
    reason = None
    try:
        ann = inspect.signature(func).return_annotation
    except (TypeError, ValueError):
        ann = inspect.Signature.empty
    if ann is not inspect.Signature.empty and ann not in _NONE_ANNOTATIONS:
        reason = f"return annotation {ann if isinstance(ann, str) else getattr(ann, '__name__', ann)!s}"
    generator = inspect.isgeneratorfunction(inspect.unwrap(func))
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(inspect.unwrap(func))))
    except (OSError, TypeError, SyntaxError):
        return reason, generator
    fn = next((n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))), None)
    if fn is not None:
        for node in _own_nodes(fn):
            if isinstance(node, ast.Return) and node.value is not None and not (
                    isinstance(node.value, ast.Constant) and node.value.value is None):
                reason = reason or "`return <value>` in its body"
            if isinstance(node, (ast.Yield, ast.YieldFrom)):
                generator = True
    return reason, generator


def _parameter_problems(params, documented, takes_kwargs, what="Parameters section") -> list[str]:
    """Missing and extra names; ``params`` is ``[(name, aliases)]``."""
    problems = []
    if params and not documented:
        problems.append(f"no {what} (signature has: {', '.join(n for n, _ in params)})")
        return problems
    missing = [n for n, aliases in params if not aliases & documented]
    if missing:
        problems.append(f"{what} lacks: {', '.join(missing)}")
    known = set().union(*(aliases for _, aliases in params)) if params else set()
    extra = sorted(documented - known)
    if extra and not takes_kwargs:
        problems.append(f"{what} documents names not in the signature: {', '.join(extra)}")
    return problems


def _signature_params(func, skip_first: bool):
    sig = inspect.signature(func)
    items = list(sig.parameters.values())
    if skip_first and items and items[0].kind in (inspect.Parameter.POSITIONAL_ONLY,
                                                  inspect.Parameter.POSITIONAL_OR_KEYWORD):
        items = items[1:]
    params, takes_kwargs = [], False
    for p in items:
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            params.append((f"*{p.name}", {f"*{p.name}", p.name}))
        elif p.kind is inspect.Parameter.VAR_KEYWORD:
            takes_kwargs = True
            params.append((f"**{p.name}", {f"**{p.name}", p.name}))
        else:
            params.append((p.name, {p.name}))
    return params, takes_kwargs


def function_problems(func, skip_first: bool = False) -> list[str]:
    """What a function's or method's docstring lacks.

    Parameters
    ----------
    func : callable
        The function (for a method: the plain function from the class ``__dict__``).
    skip_first : bool
        Whether the first parameter is ``self``/``cls`` (not documented).

    Returns
    -------
    list of str
        One message per missing or wrong part; empty when the docstring is complete.
    """
    nd, problems = _parse(func.__doc__)
    if nd is None:
        return problems
    try:
        params, takes_kwargs = _signature_params(func, skip_first)
    except (TypeError, ValueError) as exc:
        return problems + [f"no signature: {exc}"]
    problems += _parameter_problems(params, _documented_names(nd), takes_kwargs)
    reason, generator = _return_reason(func)
    if (reason or generator) and not (nd["Returns"] or nd["Yields"]):
        why = reason or "it is a generator"
        problems.append(f"returns a value ({why}) but has no Returns or Yields section")
    return problems


def attribute_docstrings(cls) -> set:
    """Names of class-body annotated attributes followed by a string literal (do-mpc style field docs).

    Parameters
    ----------
    cls : type
        A class; its bases defined in the checked packages are read too.

    Returns
    -------
    set of str
        Field names that carry an attribute docstring.
    """
    names = set()
    for klass in cls.__mro__:
        if klass is object or not (_in_packages(klass) or klass is cls):
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError, SyntaxError):
            continue
        body = next((n.body for n in tree.body if isinstance(n, ast.ClassDef)), [])
        for node, nxt in zip(body, body[1:]):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                    and isinstance(nxt.value.value, str)):
                names.add(node.target.id)
    return names


def _fields(cls) -> list[str]:
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls)]
    if issubclass(cls, tuple) and hasattr(cls, "_fields"):
        return list(cls._fields)
    return []


def class_problems(cls) -> list[str]:
    """What a class's docstring lacks (its methods are checked on their own).

    Parameters
    ----------
    cls : type
        The class.

    Returns
    -------
    list of str
        One message per missing or wrong part; empty when the docstring is complete.
    """
    # a dataclass without a docstring gets "Name(field: type = ...)", which numpydoc reads as a signature
    nd, problems = _parse(cls.__doc__)
    if nd is None:
        return problems
    if issubclass(cls, enum.Enum):
        return problems
    fields = _fields(cls)
    field_docs = attribute_docstrings(cls) | _documented_names(nd, ("Attributes",)) if fields else set()
    documented = _documented_names(nd)
    params, takes_kwargs = [], False
    init = next((vars(cls)[k] for k in ("__init__", "__new__") if k in vars(cls)), None)
    if init is not None and _is_function(init if not isinstance(init, staticmethod) else init.__func__):
        fn = init.__func__ if isinstance(init, staticmethod) else init
        params, takes_kwargs = _signature_params(fn, skip_first=True)
    # fields are reported below (a field's attribute docstring documents the __init__ parameter of its name)
    problems += _parameter_problems([(n, a) for n, a in params if n not in fields], documented - set(fields), takes_kwargs,
                                    "Parameters section of the class docstring")
    missing_fields = [f for f in fields if not f.startswith("_") and f not in field_docs and f not in documented]
    if missing_fields:
        problems.append(f"fields without an attribute docstring or Attributes entry: {', '.join(missing_fields)}")
    return problems


def item_problems(kind: str, obj) -> list[str]:
    """Dispatch on the kind of a public item.

    Parameters
    ----------
    kind : str
        As in :func:`public_items`.
    obj : object
        The function, class or raw class member.

    Returns
    -------
    list of str
        What is missing.
    """
    if kind == "class":
        return class_problems(obj)
    if kind == "property":
        fget = obj.fget if isinstance(obj, property) else obj.func
        return _parse(getattr(fget, "__doc__", None) if fget else obj.__doc__)[1]
    if kind in ("staticmethod", "classmethod"):
        return function_problems(obj.__func__, skip_first=kind == "classmethod")
    return function_problems(obj, skip_first=kind == "method")


def module_report(module: str, items: dict) -> list[str]:
    """Lines ``qualname: problem`` for one module, exemptions applied.

    Parameters
    ----------
    module : str
        Dotted module name (the one that defines the items).
    items : dict
        ``qualname -> (kind, object)`` of that module.

    Returns
    -------
    list of str
        One block per incomplete callable; empty when the module is complete.
    """
    lines = []
    for qualname in sorted(items):
        if f"{module}.{qualname}" in EXEMPT:
            continue
        kind, obj = items[qualname]
        problems = item_problems(kind, obj)
        if problems:
            lines.append(f"{module}.{qualname} ({kind})")
            lines.extend(f"    - {p}" for p in problems)
    return lines


# ----------------------------------------------------------------------------------------- the package
_MODULE_NAMES = [m for p in PACKAGES for m in discover_modules(p)]
_MODULES, _IMPORT_ERRORS = import_modules(_MODULE_NAMES)
_ITEMS = public_items(_MODULES)


def _module_lines(module: str) -> list[str]:
    lines = module_report(module, _ITEMS.get(module, {}))
    dangling = [n for n in getattr(_MODULES[module], "__all__", ()) if not hasattr(_MODULES[module], n)]
    if dangling:
        lines.append(f"{module}.__all__ lists names the module does not define: {', '.join(dangling)}")
    return lines


@pytest.mark.parametrize("module", _MODULE_NAMES)
def test_numpydoc_sections_of_public_callables(module):
    if module in _IMPORT_ERRORS:
        pytest.fail(f"{module} cannot be imported, so its docstrings cannot be checked: {_IMPORT_ERRORS[module]}")
    lines = _module_lines(module)
    if lines:
        count = sum(not ln.startswith(" ") for ln in lines)
        pytest.fail(f"{module}: {count} public callable(s) with incomplete numpydoc docstrings\n" + "\n".join(lines),
                    pytrace=False)


def test_public_api_is_found():
    # guards the discovery itself: a walker that finds nothing would pass every module vacuously
    names = {f"{m}.{q}" for m, items in _ITEMS.items() for q in items}
    assert "fxtsym.laws.rbfnn.signed_power" in names
    assert "fxtsym.models.admittance.desired_sx" in names
    assert "fxtsym.config._trajectory.Trajectory" in names  # private module, re-exported by fxtsym.config
    assert "fxtsym.config._trajectory.Trajectory.problems" in names
    assert "fxtsym_fxttviblf.claims.tviblf.check_s3_7" in names  # the paper's plugin is checked too
    assert "fxtsym.claims._registry.claim_modules" in names  # fxtsym.claim_modules, defined there


def test_public_items_rule_on_planted_modules():
    """Private module: only what a public ``__all__`` re-exports; public module without ``__all__``: its own."""
    def make(modname, *names):
        fns = []
        for nm in names:
            def fn():  # a fresh function object per name
                return None

            fn.__name__ = fn.__qualname__ = nm
            fn.__module__ = modname
            fns.append(fn)
        return fns

    impl = types.ModuleType("fxtsym._planted_impl")
    exported, hidden = make(impl.__name__, "exported", "hidden")
    impl.exported, impl.hidden, impl.__all__ = exported, hidden, ["exported", "hidden"]
    api = types.ModuleType("fxtsym.planted_api")
    api.exported, api.__all__ = exported, ["exported"]
    loose = types.ModuleType("fxtsym.planted_loose")
    (own,) = make(loose.__name__, "own")
    loose.own, loose.hidden, loose._private = own, hidden, own
    items = public_items({m.__name__: m for m in (impl, api, loose)})
    assert {m: sorted(v) for m, v in items.items()} == {"fxtsym._planted_impl": ["exported"],
                                                         "fxtsym.planted_loose": ["own"]}


def test_exemptions_are_few_justified_and_live():
    assert len(EXEMPT) <= MAX_EXEMPT, f"EXEMPT has {len(EXEMPT)} entries (at most {MAX_EXEMPT}): document instead"
    names = {f"{m}.{q}" for m, items in _ITEMS.items() for q in items}
    for name, why in EXEMPT.items():
        assert why.strip(), f"exemption {name} gives no reason"
        assert name in names, f"exemption {name} names no public callable (stale entry)"


# ------------------------------------------------------------------------------- planted errors
def _planted_missing_parameter(a, b):
    """Add two numbers.

    Parameters
    ----------
    a : float
        First.

    Returns
    -------
    float
        The sum.
    """
    return a + b


def _planted_extra_parameter(a):
    """Identity.

    Parameters
    ----------
    a : float
        The value.
    c : float
        Not in the signature.

    Returns
    -------
    float
        ``a``.
    """
    return a


def _planted_missing_returns(a, *args, **kwargs):
    """Scale a number.

    Parameters
    ----------
    a : float
        The value.
    *args : float
        Ignored.
    **kwargs
        Ignored.
    """
    if a:
        return 2 * a
    return None


def _planted_misspelt_returns(a: float) -> float:
    """Double a number.

    Parameters
    ----------
    a : float
        The value.

    Return
    ------
    float
        ``2 a``.
    """
    return 2 * a


def _planted_complete(a, b: int = 1, *, c=None) -> None:
    """Do nothing, completely documented.

    Parameters
    ----------
    a, b : int
        Two values.
    c : object, optional
        A keyword.
    """

    def inner():
        return a  # a nested function's return is not the outer function's

    inner()


def _planted_generator(n):
    """Count.

    Parameters
    ----------
    n : int
        How far.
    """
    yield from range(n)


@dataclasses.dataclass(frozen=True)
class _PlantedSettings:
    """Settings with one undocumented field."""

    k1: float = 1.0
    """Documented."""
    k2: float = 2.0

    @property
    def total(self):
        return self.k1 + self.k2

    def scaled(self, factor):
        """Fields times ``factor``.

        Parameters
        ----------
        factor : float
            Scale.
        """
        return (self.k1 * factor, self.k2 * factor)


@dataclasses.dataclass(frozen=True)
class _PlantedSettingsAttributes:
    """Settings documented by an Attributes section.

    Attributes
    ----------
    k1 : float
        First.
    k2 : float
        Second.
    """

    k1: float = 1.0
    k2: float = 2.0


@dataclasses.dataclass
class _PlantedNoDocstring:
    x: int = 0
    """The only field."""


class _PlantedPlainClass:
    """A class whose __init__ parameter is not documented."""

    def __init__(self, gain, name="x"):
        """Store.

        Parameters
        ----------
        gain : float
            Documented here, which numpydoc style does not read: the class docstring documents __init__.
        name : str
            Ditto.
        """
        self.gain, self.name = gain, name


def test_checker_reports_missing_parameter():
    assert function_problems(_planted_missing_parameter) == ["Parameters section lacks: b"]


def test_checker_reports_extra_parameter():
    assert function_problems(_planted_extra_parameter) == [
        "Parameters section documents names not in the signature: c"]


def test_checker_reports_missing_returns_and_accepts_star_args():
    assert function_problems(_planted_missing_returns) == [
        "returns a value (`return <value>` in its body) but has no Returns or Yields section"]


def test_checker_reports_misspelt_section_and_annotation_return():
    problems = function_problems(_planted_misspelt_returns)
    assert any("Unknown section Return" in p for p in problems)
    assert any("return annotation float" in p and "no Returns" in p for p in problems)


def test_checker_accepts_complete_docstring_and_reports_generator():
    assert function_problems(_planted_complete) == []
    assert function_problems(_planted_generator) == [
        "returns a value (it is a generator) but has no Returns or Yields section"]


def test_checker_dataclass_fields_and_members():
    assert class_problems(_PlantedSettings) == ["fields without an attribute docstring or Attributes entry: k2"]
    assert class_problems(_PlantedSettingsAttributes) == []
    assert class_problems(_PlantedNoDocstring) == ["no summary line"]
    assert class_problems(_PlantedPlainClass) == [
        "no Parameters section of the class docstring (signature has: gain, name)"]
    members = vars(_PlantedSettings)
    assert item_problems("property", members["total"]) == ["no docstring"]
    assert item_problems("method", members["scaled"]) == [
        "returns a value (`return <value>` in its body) but has no Returns or Yields section"]


def test_checker_module_report_names_each_callable():
    items = {"_planted_missing_parameter": ("function", _planted_missing_parameter),
             "_planted_complete": ("function", _planted_complete),
             "_PlantedSettings.total": ("property", vars(_PlantedSettings)["total"])}
    assert module_report("planted", items) == [
        "planted._PlantedSettings.total (property)", "    - no docstring",
        "planted._planted_missing_parameter (function)", "    - Parameters section lacks: b"]


def _report() -> str:
    out = []
    bad = 0
    for module in _MODULE_NAMES:
        if module in _IMPORT_ERRORS:
            out += [f"== {module}: IMPORT ERROR", f"    {_IMPORT_ERRORS[module]}", ""]
            bad += 1
            continue
        lines = _module_lines(module)
        n_items = len(_ITEMS.get(module, {}))
        if lines:
            bad += 1
            count = sum(not ln.startswith(" ") for ln in lines)
            out += [f"== {module}: {count} of {n_items} public callables incomplete", *lines, ""]
        else:
            out.append(f"== {module}: OK ({n_items} public callables)")
    total = sum(len(v) for v in _ITEMS.values())
    return f"{bad} of {len(_MODULE_NAMES)} modules incomplete; {total} public callables checked\n\n" + "\n".join(out)


if __name__ == "__main__":
    text = _report()
    if len(sys.argv) > 1:
        tmp = Path(sys.argv[1] + ".tmp")
        tmp.write_text(text + "\n")
        tmp.replace(sys.argv[1])
    else:
        print(text)
