"""The audit's hostile inputs (tools/audit.py, issue 20) kept as tests: one case per input,
each asserting the outcome a user must see -- a valid input does what it should, a hostile
one is refused with ONE line naming its field or file and the right exit status, and no
case runs code from a data file, reports a wrong result or loses a user's files.

The fast cases run in this process through ``prox_env.cli.main``; the ones that need a
process of their own (signals, file-size limits, Ray) or a prepared campaign run through
the harness itself and are marked slow.
"""

import importlib.util
import os
import sys
from pathlib import Path

import pytest

from prox_env.cli import main

_spec = importlib.util.spec_from_file_location(
    "audit", Path(__file__).resolve().parents[1] / "tools" / "audit.py")
audit = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("audit", audit)  # (its dataclasses look their module up there)
_spec.loader.exec_module(audit)

FAST = [c for c in audit.CASES if c.inprocess and not c.slow and c.python is None]
SLOW = [c for c in audit.CASES if c not in FAST]


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory):
    return audit.Fixtures(audit.REPO, tmp_path_factory.mktemp("fixtures"),
                          dict(os.environ, TQDM_DISABLE="1"))


def _prepare(case, tmp, fixtures):
    for name, content in case.files.items():
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    if case.setup is not None:
        case.setup(tmp, fixtures)


@pytest.mark.parametrize("case", FAST, ids=[c.id for c in FAST])
def test_hostile_input_in_process(case, tmp_path, monkeypatch, capsys, fixtures):
    tmp = tmp_path / "case"
    tmp.mkdir()
    _prepare(case, tmp, fixtures)
    monkeypatch.chdir(tmp)
    monkeypatch.delenv("PROX_ENV_TRUST_PICKLE", raising=False)
    argv = [audit._subst(a, tmp, audit.REPO) for a in case.argv]
    if case.expect == "debug":  # --debug before the command: the traceback is not hidden
        with pytest.raises(Exception):
            main(argv)
        return
    rc = main(argv)
    out = capsys.readouterr()
    result = audit.Result(rc, out.out, out.err, 0.0)
    verdict = case.check(tmp, result, fixtures) if case.check is not None else None
    category, why = audit.classify(case, result, verdict)
    assert category in ("OK", "clean"), f"{case.id}: {category}: {why}"
    assert not (tmp / audit.PWNED).exists()


@pytest.fixture(scope="module")
def warm(fixtures, tmp_path_factory):
    """numba's cache filled first (as the harness does), so that a case's own process
    loads the kernels instead of compiling them within its timeout."""
    audit.run_cli([], tmp_path_factory.mktemp("warm"), env=fixtures.env, timeout=1200,
                  python=audit.WARM_UP)


@pytest.mark.slow
@pytest.mark.parametrize("case", SLOW, ids=[c.id for c in SLOW])
def test_hostile_input_as_a_user(case, tmp_path, fixtures, warm):
    if case.id == "campaign-ray-unreachable":
        pytest.importorskip("ray")
    record = audit.run_case(case, tmp_path, fixtures)
    assert record["category"] in ("OK", "clean"), record


def test_the_classification_itself():
    """The harness's verdicts on made-up outcomes (so a green suite means what it says)."""
    case = audit.Case("x", "g", words=("field",))
    r = audit.Result
    assert audit.classify(case, r(2, "", "prox-env x: field must be > 0\n", 0))[0] == "clean"
    assert audit.classify(case, r(0, "", "", 0))[0] == "silent wrong"
    assert audit.classify(case, r(2, "", "prox-env x: bad\n", 0))[0] == "unclear"
    assert audit.classify(case, r(1, "", "prox-env x: field bad\n", 0))[0] == "unclear"
    assert audit.classify(case, r(2, "", "a: field\nb: field\n", 0))[0] == "unclear"
    tb = "Traceback (most recent call last):\n  File x\nValueError: field\n"
    assert audit.classify(case, r(2, "", tb, 0))[0] == "traceback"
    assert audit.classify(case, r(None, "", "", 0))[0] == "hang"
    assert audit.classify(case, r(2, "", "x field\n", 0), ("data loss", "gone"))[0] == "data loss"
    ok = audit.Case("y", "g", expect="ok")
    assert audit.classify(ok, r(0, "", "", 0))[0] == "OK"
    assert audit.classify(ok, r(2, "", "nope\n", 0))[0] == "unclear"
