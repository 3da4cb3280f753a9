"""MISRA C:2012 over every generated C file, by cppcheck's MISRA addon.

No finding of a mandatory or required rule is allowed; an advisory finding is allowed only for
a rule listed, with its reason, in docs/misra.md. (A clean run of a checker is not a
certification: docs/misra.md says what it does and does not show.) `make tools` installs
cppcheck with apt-get where it is missing and we are root, as in CI. The two checks over the
generated files (about 100 s of cppcheck on two cores) are marked `misra`: `make misra` runs
them, CI runs it after `make test`, and `make test` leaves them out.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor

import pytest

from slipguard.vehicles.config import GENERATED_DIR, REPO_ROOT

DOC = REPO_ROOT / "docs" / "misra.md"
SOURCES = sorted(GENERATED_DIR.glob("*.c"))

# MISRA C:2012 (with Amendments 1 and 2) rule categories: the mandatory and the advisory rules;
# every other rule is required.
MANDATORY = {"9.1", "12.5", "13.6", "17.3", "17.4", "17.6", "19.1", "21.13", "21.17", "21.18",
             "21.19", "21.20", "22.2", "22.4", "22.5", "22.6"}
ADVISORY = {"1.2", "2.3", "2.4", "2.5", "2.6", "2.7", "4.2", "5.9", "8.7", "8.9", "8.11", "8.13",
            "10.5", "11.4", "11.5", "12.1", "12.3", "12.4", "13.3", "13.4", "15.1", "15.4",
            "15.5", "17.5", "17.8", "18.4", "18.5", "19.2", "20.1", "20.5", "20.10", "21.12"}

pytestmark = pytest.mark.skipif(shutil.which("cppcheck") is None,
                                reason="cppcheck not installed: make tools installs it (as root)")


def category(rule: str) -> str:
    return "mandatory" if rule in MANDATORY else "advisory" if rule in ADVISORY else "required"


def deviations() -> dict[str, str]:
    """Rule -> reason, from the deviation table of docs/misra.md (rows `| 12.1 | advisory | ...`)."""
    rows = re.findall(r"^\|\s*(\d+\.\d+)\s*\|\s*advisory\s*\|(.+)\|\s*$", DOC.read_text(), re.M)
    return {rule: reason.strip() for rule, reason in rows}


def code_of(source) -> str:
    """The source and the headers it includes from generated/, without comments and with the
    file's own symbol prefix replaced by one placeholder: two files with the same code_of are
    token for token the same C under another prefix, so a checker finds the same in both."""
    prefix = source.name[: -len("filter.c")]
    parts = []
    for path in [source, *(GENERATED_DIR / h for h in sorted(set(re.findall(
            r'^#include "([^"]+)"', source.read_text(), re.M))))]:
        text = re.sub(r"/\*.*?\*/|//[^\n]*", "", path.read_text(), flags=re.S)
        parts.append(text.replace(prefix, "P_").replace(prefix.upper(), "P_"))
    return "\n".join(parts)


def representatives() -> dict[str, str]:
    """Each source's name -> the name of the first source with the same ``code_of`` (itself
    for the first): the estimators of the two families are one code under two prefixes."""
    first: dict[str, str] = {}
    return {s.name: first.setdefault(code_of(s), s.name) for s in SOURCES}


def test_sources_share_code_only_when_identical_under_the_prefix():
    """A file is represented by another only when their code, comments aside, differs by
    nothing but the prefix: the estimators of the two families, float and double; every other
    build (fixed, float, scheduled, friction-aware of each family, the paper's, the simulated
    cars, the published cars' builds, whose numbers differ) has code of its own."""
    rep = representatives()
    shared = {name: r for name, r in rep.items() if name != r}
    assert shared == {"slipguard_est_filter.c": "slipguard_bounded_est_filter.c",  # exact: codegen-text
                      "slipguard_f32_est_filter.c": "slipguard_bounded_f32_est_filter.c"}


@pytest.fixture(scope="module")
def findings() -> dict[str, list[tuple[str, str]]]:
    """source name -> [(rule, 'file:line: text')], from one cppcheck run per distinct code
    (``representatives``; a represented file gets its representative's findings)."""
    def check(name):
        run = subprocess.run(["cppcheck", "--addon=misra", "--std=c99", f"-I{GENERATED_DIR}",
                              "--quiet", str(GENERATED_DIR / name)], capture_output=True,
                             text=True, timeout=600)
        hits = re.findall(r"^(\S+:\d+):\d+: style: misra violation.*\[misra-c2012-([\d.]+)\]",
                          run.stderr, re.M)
        return name, [(rule, where) for where, rule in hits]

    rep = representatives()
    with ThreadPoolExecutor(2) as pool:  # one cppcheck per core
        checked = dict(pool.map(check, sorted(set(rep.values()))))
    return {name: checked[r] for name, r in rep.items()}


def test_the_documented_cppcheck_is_the_one_run():
    version = subprocess.run(["cppcheck", "--version"], capture_output=True, text=True).stdout
    documented = re.search(r"Cppcheck (\d+\.\d+)", DOC.read_text()).group(1)
    assert f"Cppcheck {documented}" in version, (version, documented)


@pytest.mark.misra
@pytest.mark.slow
def test_no_mandatory_or_required_rule_is_broken(findings):
    bad = [f"{where}: rule {rule} ({category(rule)})" for name, hits in findings.items()
           for rule, where in hits if category(rule) != "advisory"]
    assert not bad, "MISRA C:2012 mandatory/required findings:\n" + "\n".join(bad)


@pytest.mark.misra
@pytest.mark.slow
def test_every_advisory_finding_is_a_documented_deviation(findings):
    listed = deviations()
    assert listed and all(reason for reason in listed.values())
    bad = sorted({f"rule {rule} ({name})" for name, hits in findings.items()
                  for rule, _ in hits if category(rule) == "advisory" and rule not in listed})
    assert not bad, "advisory findings not listed in docs/misra.md:\n" + "\n".join(bad)


@pytest.mark.slow
def test_the_checker_sees_a_violation(tmp_path):
    """The addon really runs: a file with a required-rule violation (15.6: a body without
    braces; 11.9: 0 as a null pointer) is reported."""
    bad = tmp_path / "bad.c"
    bad.write_text("int f(const int *p);\nint f(const int *p) {\n  int s = 0, i;\n"
                   "  for (i = 0; i < 2; ++i) s += i;\n  if (p == 0) {\n    return 1;\n  }\n"
                   "  return s;\n}\n")
    run = subprocess.run(["cppcheck", "--addon=misra", "--std=c99", "--quiet", str(bad)],
                         capture_output=True, text=True, timeout=120)
    rules = set(re.findall(r"\[misra-c2012-([\d.]+)\]", run.stderr))
    assert {"15.6", "11.9"} <= rules, run.stderr
