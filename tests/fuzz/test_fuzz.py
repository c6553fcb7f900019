"""Every reader, fed mutants of real files, ends in a located FacerError or a clean accept.

A few hundred deterministic mutants per reader (``make fuzz`` runs ten thousand each with a
summary table); each reader's mutants run in a child process under a memory cap and a
per-mutant timeout (see ``harness.py``). A failure lists the mutants that escaped, with the
command that reproduces one.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import harness  # noqa: E402

MUTANTS = 200



@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return harness.write_seeds(tmp_path_factory.mktemp("seeds"))


@pytest.fixture(scope="module")
def reports(seeds):
    """Every reader's mutants, two readers at a time (one child process each)."""
    return harness.run_readers(seeds, MUTANTS)


@pytest.mark.parametrize("reader", harness.READERS)
def test_reader_survives_mutants(reader, reports):
    report = reports[reader]
    assert report.mutants == MUTANTS
    assert report.accepted + report.clean + report.failures == MUTANTS
    # the seeds are valid and the mutants varied: both outcomes occur
    assert report.accepted > 0 and report.clean > 0, harness.table([report])
    problems = [f"escape #{i}: {d}" for i, d in harness.distinct(report.escapes)]
    problems += [f"timeout #{i} (> {harness.TIMEOUT:g} s)" for i in report.timeouts]
    problems += [f"crash #{i}: exit {code}" for i, code in report.crashes]
    assert not problems, (
        f"{reader}: {report.failures} of {MUTANTS} mutants escaped; reproduce one with "
        f"`python tests/fuzz/harness.py {reader} --repro N`:\n" + "\n".join(problems[:20]))


def test_mutants_are_deterministic(seeds):
    a = harness.mutant_text("clip", seeds["clip"], 17)
    assert a == harness.mutant_text("clip", seeds["clip"], 17)
    assert a != harness.mutant_text("clip", seeds["clip"], 18)


def test_an_escape_a_timeout_and_a_crash_are_reported(tmp_path, monkeypatch):
    """The harness itself: a reader that raises a plain exception, hangs or dies is caught."""
    seed = tmp_path / "x.txt"
    seed.write_text("1 2 3\n")
    for kind, field in (("raise", "escapes"), ("hang", "timeouts"), ("die", "crashes")):
        report = harness.run_reader(f"selftest_{kind}", [seed], 1, timeout=1.0)
        assert len(getattr(report, field)) == 1 and report.failures == 1, (kind, report)
