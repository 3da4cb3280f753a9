"""MISRA C:2012 over every generated C file, by cppcheck's MISRA addon.

No finding of a mandatory or required rule is allowed; an advisory finding is allowed only for
a rule listed, with its reason, in docs/misra.md. (A clean run of a checker is not a
certification: docs/misra.md says what it does and does not show.) `make tools` installs
cppcheck with apt-get where it is missing and we are root, as in CI.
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


@pytest.fixture(scope="module")
def findings() -> dict[str, list[tuple[str, str]]]:
    """source name -> [(rule, 'file:line: text')], from one cppcheck run per file."""
    def check(source):
        run = subprocess.run(["cppcheck", "--addon=misra", "--std=c99", f"-I{GENERATED_DIR}",
                              "--quiet", str(source)], capture_output=True, text=True,
                             timeout=600)
        hits = re.findall(r"^(\S+:\d+):\d+: style: misra violation.*\[misra-c2012-([\d.]+)\]",
                          run.stderr, re.M)
        return source.name, [(rule, where) for where, rule in hits]

    with ThreadPoolExecutor(2) as pool:  # one cppcheck per core
        return dict(pool.map(check, SOURCES))


def test_the_documented_cppcheck_is_the_one_run():
    version = subprocess.run(["cppcheck", "--version"], capture_output=True, text=True).stdout
    documented = re.search(r"Cppcheck (\d+\.\d+)", DOC.read_text()).group(1)
    assert f"Cppcheck {documented}" in version, (version, documented)


@pytest.mark.slow
def test_no_mandatory_or_required_rule_is_broken(findings):
    bad = [f"{where}: rule {rule} ({category(rule)})" for name, hits in findings.items()
           for rule, where in hits if category(rule) != "advisory"]
    assert not bad, "MISRA C:2012 mandatory/required findings:\n" + "\n".join(bad)


@pytest.mark.slow
def test_every_advisory_finding_is_a_documented_deviation(findings):
    listed = deviations()
    assert listed and all(reason for reason in listed.values())
    bad = sorted({f"rule {rule} ({name})" for name, hits in findings.items()
                  for rule, _ in hits if category(rule) == "advisory" and rule not in listed})
    assert not bad, "advisory findings not listed in docs/misra.md:\n" + "\n".join(bad)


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
