"""What every settings table shares: the error type, number parsing and vector coercion."""
from __future__ import annotations

import re
import tomllib
from numbers import Real
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ConfigError", "odd_ratio", "parse_number", "read_toml", "vec", "diag", "raise_if", "parse_formula", "with_field_docs", "type_problems", "field_docs", "is_number"]


class ConfigError(ValueError):
    """One or more parameters break the paper's conditions (all listed).

    Parameters
    ----------
    problems : iterable of str
        One message per violated condition, each naming the parameter (``[gains] k1``).
    """

    def __init__(self, problems):
        self.problems = list(dict.fromkeys(problems))
        super().__init__("invalid configuration:\n  - " + "\n  - ".join(self.problems))


def raise_if(problems) -> None:
    """Raise :class:`ConfigError` if ``problems`` is not empty.

    Parameters
    ----------
    problems : list of str
        Messages naming the parameter and the broken condition.

    Raises
    ------
    ConfigError
        Listing every message.
    """
    if problems:
        raise ConfigError(problems)


def odd_ratio(x: float, max_den: int = 1001) -> Fraction | None:
    """``x`` as ``a/b`` with ``a, b`` odd integers (Lemmas 3 and 6), or ``None``.

    Parameters
    ----------
    x : float
        The exponent (``q_c``).
    max_den : int
        Largest denominator tried.

    Returns
    -------
    fractions.Fraction or None
        The odd ratio equal to ``x`` to 1e-12, if there is one.
    """
    f = Fraction(x).limit_denominator(max_den)
    if abs(float(f) - x) > 1e-12 or f.numerator % 2 == 0 or f.denominator % 2 == 0:
        return None
    return f


def vec(x, n: int | None = None) -> tuple:
    """``x`` as a flat tuple of floats (a scalar is broadcast to ``n`` entries when ``n`` is given).

    Parameters
    ----------
    x : float or sequence of float
        The value of a per-axis field.
    n : int, optional
        Length to broadcast a scalar to.

    Returns
    -------
    tuple of float
    """
    a = np.atleast_1d(np.asarray(x, dtype=float)).reshape(-1)
    if n is not None and a.size == 1:
        a = np.repeat(a, n)
    return tuple(float(v) for v in a)


def diag(x) -> tuple:
    """Diagonal of a gain given as a vector or a (diagonal) matrix.

    Parameters
    ----------
    x : sequence of float or sequence of sequence of float
        A vector (the diagonal) or a square matrix.

    Returns
    -------
    tuple of float
    """
    a = np.asarray(x, dtype=float)
    return vec(np.diag(a) if a.ndim == 2 else a)


_RATIO = re.compile(r"\s*([+-]?\d+)\s*/\s*(\d+)\s*")


def parse_number(v: Any) -> Any:
    """TOML value with ``"a/b"`` strings read as fractions (``q_c = "99/101"``), recursively in lists.

    Parameters
    ----------
    v : object
        A TOML value.

    Returns
    -------
    object
        ``v`` with every ``"a/b"`` string replaced by the float ``a/b``.

    Raises
    ------
    ValueError
        If a ``"a/b"`` string divides by zero.
    """
    m = _RATIO.fullmatch(v) if isinstance(v, str) else None
    if m:  # other strings (readings, SymPy expressions of bounds and barriers) stay strings
        if int(m[2]) == 0:
            raise ValueError(f"{v!r} divides by zero")
        return float(Fraction(int(m[1]), int(m[2])))
    if isinstance(v, list):
        return [parse_number(x) for x in v]
    return v


def read_toml(path: str | Path) -> dict:
    """The tables of a TOML file.

    Parameters
    ----------
    path : str or pathlib.Path
        The scenario file.

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    ConfigError
        Naming the file if it is missing or not valid TOML.
    """
    if not isinstance(path, (str, Path)):
        raise ConfigError([f"config file must be a path, got {path!r}"])
    p = Path(path)
    if p.is_dir():
        raise ConfigError([f"config file {str(p)!r} is a directory, not a TOML file"])
    if not p.is_file():
        raise ConfigError([f"config file {str(p)!r} does not exist"])
    try:
        return tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError([f"config file {str(p)!r} is not valid TOML: {exc}"]) from None
    except RecursionError:
        raise ConfigError([f"config file {str(p)!r} nests tables or arrays too deeply"]) from None


#: functions a formula of a scenario file may call (SymPy names)
FORMULA_FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log",
                     "sqrt", "Abs", "Min", "Max", "sign", "pi", "E")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
_FORMULA_CHARS = re.compile(r"[0-9A-Za-z_+\-*/().,\s]*")


def _costly(text: str) -> str | None:
    """Why SymPy would take unbounded time or memory on ``text`` (integers are exact), or ``None``.

    ``9**9**9`` or ``(9**9)**(9**9)`` is an exact integer with hundreds of millions of digits: a power
    with a constant exponent must have a plain number of magnitude <= 100 (or a ratio of two) there.
    """
    import ast

    try:
        tree = ast.parse(text.strip() or "0", mode="eval")
    except (SyntaxError, RecursionError, MemoryError, ValueError):
        return None  # the SymPy parser reports the syntax error itself
    if len(text) > 20000:
        return "is longer than 20000 characters"

    def small(e) -> bool:
        if isinstance(e, ast.UnaryOp) and isinstance(e.op, (ast.USub, ast.UAdd)):
            return small(e.operand)
        if isinstance(e, ast.BinOp) and isinstance(e.op, ast.Div):
            return small(e.left) and small(e.right)
        return isinstance(e, ast.Constant) and isinstance(e.value, (int, float)) and abs(e.value) <= 100

    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, int) and abs(node.value) > 10**30:
            return "has an integer of more than 30 digits"
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            constant = not any(isinstance(n, ast.Name) and n.id not in ("pi", "E") for n in ast.walk(node.right))
            if constant and not small(node.right):
                return "raises to a constant power that is not a plain number of magnitude <= 100"
    return None


def parse_formula(text: str, symbols: dict):
    """A SymPy expression from the text of a scenario file, in ``symbols`` and :data:`FORMULA_FUNCTIONS` only.

    SymPy's parser evaluates its input as Python, so the text is first restricted to numbers, the
    given symbols, the listed functions, arithmetic and parentheses: a scenario file cannot run code.

    Parameters
    ----------
    text : str
        The formula (``"0.48 + 0.1*cos(0.2*t - pi/3)"``).
    symbols : dict of str to sympy.Symbol
        The names the formula may use.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ValueError
        Naming what is not allowed, or why the text does not parse.
    """
    import sympy as sp
    from sympy.parsing.sympy_parser import parse_expr, standard_transformations

    if not isinstance(text, str):
        raise ValueError(f"{text!r} is not a string")
    if not _FORMULA_CHARS.fullmatch(text):
        bad = sorted(set(_FORMULA_CHARS.sub("", text)))
        raise ValueError(f"{text!r} has characters {bad}; a formula has numbers, names, + - * / ** ( ) and ,")
    unknown = sorted({w for w in _IDENT.findall(text) if w not in symbols and w not in FORMULA_FUNCTIONS
                      and not re.fullmatch(r"e\d*", w)} - {"e"})
    if unknown:
        raise ValueError(f"{text!r} has names {unknown}; allowed: {sorted(symbols)} and {list(FORMULA_FUNCTIONS)}")
    why = _costly(text)
    if why:
        raise ValueError(f"{text!r} {why}")
    try:
        expr = parse_expr(text, local_dict=dict(symbols), transformations=standard_transformations)
    except Exception as exc:  # SyntaxError, TokenError, TypeError from the parser
        raise ValueError(f"{text!r} is not a SymPy expression: {exc}") from None
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"{text!r} is not an expression")
    return expr


def with_field_docs(cls):
    """Class decorator: the attribute docstring of each field (do-mpc style) also in ``help(cls)``.

    Python drops the string literal after a field at run time; this reads it from the source and
    appends a numpydoc ``Attributes`` section to the class docstring. The source is read on the first
    access of ``cls.__doc__`` (``help``, numpydoc), not when the class is defined: reading and parsing the
    sources of the sixteen tables cost 0.1 s of every ``import fxtsym.config`` (issue 20).

    Parameters
    ----------
    cls : type
        A dataclass whose fields are each followed by a docstring.

    Returns
    -------
    type
        ``cls``, with ``__doc__`` extended.
    """
    cls.__doc__ = _FieldDocs(cls.__doc__)
    return cls


class _FieldDocs:
    """A class's ``__doc__`` with its fields' docstrings, made on first access (``type.__doc__`` calls the
    ``__get__`` of what the class dict holds under ``__doc__``)."""

    def __init__(self, doc):
        self.doc, self.full = doc, None

    def __get__(self, obj, owner=None):
        if self.full is None:
            import inspect
            import textwrap

            cls = owner if owner is not None else type(obj)
            docs = field_docs(cls)
            rows = [f"{name} : {cls.__annotations__.get(name, '')}\n"
                    + textwrap.fill(doc, 96, initial_indent="    ", subsequent_indent="    ")
                    for name, doc in docs.items()]
            self.full = (inspect.cleandoc(self.doc or "") + "\n\nAttributes\n----------\n" + "\n".join(rows)
                         if rows else self.doc)
        return self.full


def field_docs(cls) -> dict:
    """The attribute docstring of each field of a class (the string literal after it), read from the source.

    Parameters
    ----------
    cls : type

    Returns
    -------
    dict of str to str
        Field name -> its docstring with whitespace collapsed; empty where the source is not available.
    """
    import ast
    import inspect
    import textwrap

    try:
        body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    except (OSError, TypeError):  # no source (frozen application): no field docs
        return {}
    return {a.target.id: " ".join(b.value.value.split()) for a, b in zip(body, body[1:])
            if isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name) and isinstance(b, ast.Expr)
            and isinstance(b.value, ast.Constant) and isinstance(b.value.value, str)}


def is_number(v) -> bool:
    """Whether ``v`` is a real number and not a bool (TOML's ``true`` is no number).

    Parameters
    ----------
    v : object

    Returns
    -------
    bool
    """
    return isinstance(v, Real) and not isinstance(v, bool)


def _number_problem(v) -> str | None:
    if not is_number(v):
        return f"must be a number, got {v!r} ({type(v).__name__})"
    try:
        float(v)
    except OverflowError:
        return f"is too large for a float, got an integer of {len(str(abs(v)))} digits"
    return None


def _default(f):
    from dataclasses import MISSING

    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return None


#: the list-of-formula fields whose default is empty: asymmetric bounds, and the signals fe, x_d (issue 18)
_FORMULA_LISTS = ("lower", "upper", "fe", "x_d")
#: list-of-name fields (``[plant] joints``) and table fields (``[plant] fixed``) whose default is empty
_NAME_LISTS, _TABLES = ("joints",), ("fixed",)


def type_problems(table: str, obj, *, matrices=()) -> list:
    """Type of every field of a settings table, checked before any coercion (a bool is not a number).

    The kind of each field is that of its default: a number, an integer, a string, a boolean, a
    vector of numbers (a number broadcasts; the fields in ``matrices`` may be square matrices), a
    list of strings, or ``"min"``/a vector (``iblf_bound``).

    Parameters
    ----------
    table : str
        The TOML table, for the messages (``"gains"``).
    obj : dataclass instance
        The table as constructed, before ``__post_init__`` coerces it.
    matrices : iterable of str
        Fields that may also be given as a matrix (a list of rows).

    Returns
    -------
    list of str
        One message per field of the wrong type, naming ``[table] field``.
    """
    from dataclasses import fields

    out = []
    for f in fields(obj):
        v, d = getattr(obj, f.name), _default(f)
        where = f"[{table}] {f.name}"
        if f.name in _TABLES:
            if not (isinstance(v, dict) or isinstance(v, tuple) and all(isinstance(e, tuple) and len(e) == 2 for e in v)):
                out.append(f"{where} must be a table of name = number, got {v!r}")
        elif f.name in _NAME_LISTS:
            if not (isinstance(v, (list, tuple)) and all(isinstance(e, str) and e for e in v)):
                out.append(f"{where} must be a list of names, got {v!r}")
        elif isinstance(d, bool):
            if not isinstance(v, bool):
                out.append(f"{where} must be true or false, got {v!r}")
        elif isinstance(d, int):
            if not (isinstance(v, int) and not isinstance(v, bool)):
                out.append(f"{where} must be an integer, got {v!r} ({type(v).__name__})")
        elif isinstance(d, float) or (d is None and "float" in str(f.type)):
            if v is None and d is None:
                continue
            why = _number_problem(v)
            if why:
                out.append(f"{where} {why}")
        elif isinstance(d, str) and f.name != "iblf_bound":
            if not isinstance(v, str):
                out.append(f"{where} must be a string, got {v!r} ({type(v).__name__})")
        elif isinstance(d, tuple) and (not d and f.name in _FORMULA_LISTS or d and isinstance(d[0], str)):
            if not (isinstance(v, str) or isinstance(v, (list, tuple)) and all(isinstance(e, str) for e in v)):
                out.append(f"{where} must be a list of strings (SymPy expressions in t), got {v!r}")
        elif isinstance(d, tuple) or f.name == "iblf_bound":
            if f.name == "iblf_bound" and isinstance(v, str):
                if v != "min":
                    out.append(f"{where} must be \"min\" or one positive bound per axis, got {v!r}")
                continue
            rows = v if isinstance(v, (list, tuple)) else None
            if is_number(v) and f.name != "iblf_bound":
                why = _number_problem(v)
            elif rows is None or not rows and f.name not in ("lower", "upper"):
                why = f"must be a list of numbers, got {v!r}"
            elif f.name in matrices and rows and all(isinstance(r, (list, tuple)) for r in rows):
                bad = [e for r in rows for e in r if _number_problem(e)]
                why = (f"must be a matrix of numbers, got {v!r}" if bad or len({len(r) for r in rows}) != 1
                       else None)
            else:
                bad = [e for e in rows if _number_problem(e)]
                why = f"must be a list of numbers, got {v!r}" if bad else None
                if bad and all(is_number(e) for e in bad):
                    why = f"has an entry that {_number_problem(bad[0])}"
            if why:
                out.append(f"{where} {why}")
    return out
