"""What every settings table shares: the error type, number parsing and vector coercion."""
from __future__ import annotations

import re
import tomllib
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ConfigError", "odd_ratio", "parse_number", "read_toml", "vec", "diag", "raise_if", "parse_formula", "with_field_docs"]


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
    p = Path(path)
    if not p.is_file():
        raise ConfigError([f"config file {str(p)!r} does not exist"])
    try:
        return tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError([f"config file {str(p)!r} is not valid TOML: {exc}"]) from None


#: functions a formula of a scenario file may call (SymPy names)
FORMULA_FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log",
                     "sqrt", "Abs", "Min", "Max", "sign", "pi", "E")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
_FORMULA_CHARS = re.compile(r"[0-9A-Za-z_+\-*/().,\s]*")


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
    appends a numpydoc ``Attributes`` section to the class docstring.

    Parameters
    ----------
    cls : type
        A dataclass whose fields are each followed by a docstring.

    Returns
    -------
    type
        ``cls``, with ``__doc__`` extended.
    """
    import ast
    import inspect
    import textwrap

    try:
        body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    except (OSError, TypeError):  # no source (frozen application): keep the class docstring as it is
        return cls
    rows = []
    for a, b in zip(body, body[1:]):
        if (isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name) and isinstance(b, ast.Expr)
                and isinstance(b.value, ast.Constant) and isinstance(b.value.value, str)):
            doc = textwrap.fill(" ".join(b.value.value.split()), 96, initial_indent="    ",
                                subsequent_indent="    ")
            rows.append(f"{a.target.id} : {ast.unparse(a.annotation)}\n{doc}")
    if rows:
        cls.__doc__ = (inspect.cleandoc(cls.__doc__ or "") + "\n\nAttributes\n----------\n" + "\n".join(rows))
    return cls
