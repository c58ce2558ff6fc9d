"""The claim registry (``@claim``): one decorated function per claim, unique ids, the paper's order."""
from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import pytest

from fxtsym import verify
from fxtsym.claims import SEP, TOPICS, DuplicateClaimError, all_claims
from fxtsym.claims._registry import Registry
from conftest import PAPER

ROOT = Path(__file__).resolve().parents[1]
#: written by the pre-refactor catalogue (``derivations/``); read here as the oracle of ids and order
OLD_REPORT = ROOT / "reports" / "derivations.json"


def _check(printed, ctx):
    return verify.Result("pass", "x")


def test_registry_rejects_a_duplicate_id():
    reg = Registry()
    reg.claim("s3_5", section="III", latex="a", printed=1)(_check)
    with pytest.raises(DuplicateClaimError, match="s3_5"):
        reg.claim("s3_5", section="III", latex="b", printed=2)(lambda p, c: None)
    assert reg.ids() == ["s3_5"]


def test_registry_rejects_a_duplicate_id_of_the_paper_catalogue():
    from fxtsym.claims import claim

    with pytest.raises(DuplicateClaimError, match="'eq1'"):
        claim("eq1", section="II-A", latex="x", printed=0)(_check)
    assert [c.id for c in all_claims()].count("eq1") == 1


@pytest.mark.parametrize("kwargs,msg", [({"section": "", "latex": "a"}, "section"),
                                         ({"section": "III", "latex": ""}, "latex"),
                                         ({"section": "III", "latex": ["a", " "]}, "latex")])
def test_registry_refuses_a_claim_without_section_or_latex(kwargs, msg):
    with pytest.raises(TypeError, match=msg):
        Registry().claim("x1", printed=0, **kwargs)


def test_registry_builds_lazy_printed_objects_fresh_and_joins_fragments():
    reg = Registry()
    calls = []

    @reg.claim("a.b", section="IV", latex=("first", "second"), printed=lambda: calls.append(1) or [1, 2])
    def check_a(printed, ctx):
        return verify.Result("pass", "x")

    assert calls == []  # nothing built at registration
    c1, = reg.claims()
    c2, = reg.claims()
    assert c1.printed == [1, 2] and c1.printed is not c2.printed and len(calls) == 2
    assert c1.latex == "first" + SEP + "second" and c1.check is check_a


def test_all_claims_ids_and_order_equal_the_pre_refactor_catalogue():
    old = [r["id"] for r in json.loads(OLD_REPORT.read_text())["claims"]]
    assert len(old) == 95
    assert [c.id for c in all_claims()] == old


#: the one labelled claim checked out of the .tex's label order: the NN law (s3_32) is printed after (s3_22)
#: but checked after (s3_31), where the closed-loop proof starts using it
CHECKED_OUT_OF_TEX_ORDER = {"s3_32"}


@pytest.mark.skipif(not PAPER.exists(), reason="paper source not available")
def test_labelled_claims_follow_the_label_order_of_the_tex():
    """Independent of the report: the first claim of each ``\\label`` of Sections II-III appears in the
    catalogue in the .tex's label order."""
    tex = PAPER.read_text()
    labels = re.findall(r"\\label\{([^}]*)\}", tex)
    pos = {lab: i for i, lab in reversed(list(enumerate(labels)))}
    seen = []
    for c in all_claims():
        lab = c.id.split(".")[0]
        if (lab in pos and not lab.startswith("sec") and lab not in seen and lab not in CHECKED_OUT_OF_TEX_ORDER
                and pos[lab] < pos["sec4"]):
            seen.append(lab)
    assert len(seen) >= 45
    assert [pos[lab] for lab in seen] == sorted(pos[lab] for lab in seen), seen


def test_every_check_is_decorated_where_it_is_defined():
    """Adding a claim is one decorated function: every claim's check is a function of its topic module
    whose definition carries the ``@claim`` decorator with that id."""
    ids_in_source = []
    for topic in TOPICS:
        tree = ast.parse((ROOT / "fxtsym" / "claims" / f"{topic}.py").read_text())
        for node in tree.body:
            if isinstance(node, ast.FunctionDef):
                for d in node.decorator_list:
                    if isinstance(d, ast.Call) and getattr(d.func, "id", "") == "claim":
                        ids_in_source.append((d.args[0].value, f"fxtsym.claims.{topic}", node.name))
    got = [(c.id, c.check.__module__, c.check.__name__) for c in all_claims()]
    assert got == ids_in_source


def test_nothing_in_fxtsym_imports_the_claims_except_the_verifier_cli():
    offenders = []
    for path in (ROOT / "fxtsym").rglob("*.py"):
        rel = path.relative_to(ROOT / "fxtsym").as_posix()
        if rel.startswith("claims/") or rel in ("verify.py", "cli.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            mods = ([a.name for a in node.names] if isinstance(node, ast.Import)
                    else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(m == "fxtsym.claims" or m.startswith("fxtsym.claims.") or m.split(".")[0] == "derivations"
                   for m in mods):
                offenders.append(rel)
    assert offenders == []
