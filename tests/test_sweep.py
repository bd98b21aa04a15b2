"""Sweeps from Python on the local backend: the rows are the runs' own, a dead worker is a row, resuming loses nothing."""
from __future__ import annotations

import csv
import os
import signal
from dataclasses import replace

import pytest

from scarab.sweep import LocalBackend, TableError, load_sweep, prepare, read_table, render, run_row, run_sweep, \
    summarize
from scarab.sweep.table import Journal
from scarab.sweep.work import Row

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWEEP = f"""\
spec: {ROOT}/specs/wanderer.yaml
params:
  near: [300, 1000]
worlds: [{ROOT}/worlds/arena.yaml, {ROOT}/worlds/rooms.yaml]
seeds: 3
duration: 25
expect:
  - contacts: {{max: 0}}
"""


@pytest.fixture
def plan(tmp_path):
    path = tmp_path / "near.yaml"
    path.write_text(SWEEP)
    return prepare(load_sweep(str(path)))


def lines(path) -> list[str]:
    with open(path, encoding="utf-8") as fh:
        return fh.read().splitlines()


def crash_on_seed_2(case, figures):
    """A runner whose process dies (a segmentation fault) on the runs of seed 2."""
    if case.seed == 2:
        os.kill(os.getpid(), signal.SIGSEGV)
    return run_row(case, figures)


def where(case, figures):
    """A runner that answers with the worker's process and session ids in place of the figures."""
    return Row("pass", "", (os.getpid(), os.getsid(0)) + (None,) * (len(figures) - 2))


@pytest.mark.parametrize("own", [True, False])
def test_each_worker_runs_in_a_session_of_its_own_unless_told(plan, tmp_path, own):
    out = str(tmp_path / "where.csv")
    run_sweep(plan, out, LocalBackend(2, runner=where, own_session=own))
    figures = plan.job.figures
    ids = {(row[figures[0]], row[figures[1]]) for row in read_table(out).rows}
    assert len({pid for pid, _ in ids}) == 2  # two workers made the runs
    if own:
        assert all(sid == pid for pid, sid in ids)  # each leads its own session: a CPU share of its own
    else:
        assert {sid for _, sid in ids} == {os.getsid(0)}  # this process's session


def test_the_rows_are_the_runs_of_a_plain_loop_whatever_the_jobs(plan, tmp_path):
    one, two = str(tmp_path / "one.csv"), str(tmp_path / "two.csv")
    first = run_sweep(plan, one, LocalBackend(1))
    second = run_sweep(plan, two, LocalBackend(2))
    assert first.ran == second.ran == len(plan.runs) == 12 and not first.interrupted
    assert lines(one)[0] == ",".join(plan.columns)
    assert sorted(lines(one)[1:]) == sorted(lines(two)[1:])
    # the same as running each case here, one after the other
    expected = {}
    for run in plan.runs:
        row = run_row(replace(plan.job.templates[run.template], seed=run.seed), plan.job.figures)
        expected[run.key] = [row.status, row.detail, *[repr(v) if isinstance(v, float) else str(v) for v in row.values]]
    table = {cells[0]: cells[len(plan.runs[0].cells):-1] for cells in csv.reader(lines(two)[1:])}
    assert table == expected
    assert {cells[0] for cells in expected.values()} == {"pass", "fail"}  # near 1000 touches a wall: both kinds
    assert first.count("pass") + first.count("fail") == 12 and not first.all_passed


def test_a_worker_that_dies_is_a_row_and_the_sweep_goes_on(plan, tmp_path):
    out = str(tmp_path / "crash.csv")
    got = []
    outcome = run_sweep(plan, out, LocalBackend(2, runner=crash_on_seed_2), on_row=lambda run, row: got.append(run))
    assert outcome.ran == 12 == len(got) and outcome.count("error") == 4  # 2 params x 2 worlds have a seed 2
    table = read_table(out)
    for row in table.rows:
        if row["seed"] == 2:
            assert row["status"] == "error"
            assert row["detail"] == "the worker process died (killed by signal SIGSEGV) during this run"
            assert all(row[f] is None for f in table.figures)
        else:
            assert row["status"] in ("pass", "fail") and row["distance_mm"] > 0
    assert not outcome.all_passed


def test_a_run_that_raises_is_a_row_with_its_error(plan):
    case = plan.job.templates[0]
    broken = replace(case, plan={**case.plan, "nodes": case.plan["nodes"][:-1]})
    assert run_row(broken, plan.job.figures) == Row(
        "error", "this plan was changed after it was compiled (its digest does not match); "
                 "compile the spec again (scarab build SPEC -o PLAN)")


def test_resume_drops_a_torn_last_line_and_makes_only_the_missing_runs(plan, tmp_path):
    whole = str(tmp_path / "whole.csv")
    run_sweep(plan, whole, LocalBackend(2))
    cut = str(tmp_path / "cut.csv")
    text = open(whole, encoding="utf-8").read().splitlines(keepends=True)
    with open(cut, "w", encoding="utf-8") as fh:
        fh.write("".join(text[:6]) + text[6][:17])  # five rows, and a sixth cut short as a kill would
    made = []
    outcome = run_sweep(plan, cut, LocalBackend(2), resume=True, on_row=lambda run, row: made.append(run.key))
    assert outcome.before == 5 and outcome.ran == 7 == len(made)
    assert not {line.split(",")[0] for line in text[1:6]} & set(made)  # none done twice
    assert outcome.notes == [f"{cut}: its last line was cut short (a row being written when the sweep stopped): "
                             "dropped, its run is made again"]
    assert sorted(lines(cut)) == sorted(lines(whole))  # none lost
    again = run_sweep(plan, cut, LocalBackend(2), resume=True)
    assert again.ran == 0 and again.before == 12 and again.notes == []


def test_results_that_are_not_this_sweep_s_are_not_resumed(plan, tmp_path):
    out = str(tmp_path / "r.csv")
    run_sweep(plan, out, LocalBackend(2))
    with pytest.raises(TableError) as err:
        run_sweep(plan, out, LocalBackend(2))
    assert err.value.render() == (f"error: {out} exists\n  hint: --resume goes on with the runs it lacks; "
                                  "-o names another file; delete it to start again")
    text = lines(out)
    damaged = text[:3] + ["near=300,300"] + text[3:]
    (tmp_path / "d.csv").write_text("\n".join(damaged) + "\n")
    with pytest.raises(TableError) as err:
        run_sweep(plan, str(tmp_path / "d.csv"), LocalBackend(2), resume=True)
    assert str(err.value) == f"{tmp_path}/d.csv:4: damaged line (not a row of {len(plan.columns)} cells)"
    (tmp_path / "o.csv").write_text("key,near,world,seed,status,detail,digest\n")
    with pytest.raises(TableError) as err:
        run_sweep(plan, str(tmp_path / "o.csv"), LocalBackend(2), resume=True)
    assert str(err.value).startswith(f"{tmp_path}/o.csv:1: these results have other columns than this sweep's "
                                     "(key, near, world, seed, status, detail, digest instead of key, near, world")
    other = prepare(load_sweep(str(_write(tmp_path / "longer.yaml", SWEEP.replace("duration: 25", "duration: 26")))))
    with pytest.raises(TableError) as err:
        run_sweep(other, out, LocalBackend(2), resume=True)
    assert str(err.value) == (
        f"{out}: 12 of its rows were made by other runs than this sweep's of the same key (first: near=300 "
        "world=arena seed=1): the spec, a world, the duration, the assertions or the figures changed, or the "
        "sweep was started from another directory")
    assert lines(out) == text  # nothing written


def _write(path, text):
    path.write_text(text)
    return path


def test_more_seeds_later_resume_the_same_file(plan, tmp_path):
    out = str(tmp_path / "r.csv")
    run_sweep(plan, out, LocalBackend(2))
    more = prepare(load_sweep(str(_write(tmp_path / "more.yaml", SWEEP.replace("seeds: 3", "seeds: 4")))))
    outcome = run_sweep(more, out, LocalBackend(2), resume=True)
    assert (outcome.before, outcome.ran, len(outcome.rows)) == (12, 4, 16)
    fewer = prepare(load_sweep(str(_write(tmp_path / "fewer.yaml", SWEEP.replace("seeds: 3", "seeds: 1")))))
    outcome = run_sweep(fewer, out, LocalBackend(2), resume=True)
    assert (outcome.before, outcome.ran, len(outcome.rows)) == (4, 0, 4)
    assert outcome.notes == [f"{out}: 12 rows of runs that are not in this sweep (fewer params or seeds?) are "
                             "kept in the file and left out here"]


def test_the_parquet_copy_holds_the_csv_s_rows(plan, tmp_path):
    out = str(tmp_path / "r.csv")
    outcome = run_sweep(plan, out, LocalBackend(2))
    assert outcome.parquet == str(tmp_path / "r.parquet")
    csv_table, parquet = read_table(out), read_table(outcome.parquet)
    assert parquet.columns == csv_table.columns == plan.columns
    assert parquet.rows == csv_table.rows
    assert parquet.params == ["near"] and parquet.figures == list(plan.job.figures)


def test_the_summary_is_per_combination_over_worlds_and_seeds(plan, tmp_path):
    out = str(tmp_path / "r.csv")
    outcome = run_sweep(plan, out, LocalBackend(2))
    table = read_table(out)
    summaries = summarize(plan, outcome.rows)
    assert [s.values for s in summaries] == [{"near": "300"}, {"near": "1000"}]
    for s in summaries:
        mine = [r for r in table.rows if str(r["near"]) == s.values["near"]]
        distances = [r["distance_mm"] for r in mine]
        assert s.runs == 6 and s.passed == sum(r["status"] == "pass" for r in mine)
        st = s.figures["distance_mm"]
        assert (st.n, st.min, st.max) == (6, min(distances), max(distances))
        assert st.mean == pytest.approx(sum(distances) / 6)
    text = render(plan, summaries).splitlines()
    assert text[0].split() == ["near", "runs", "passed", "distance_mm", "contacts", "contact_time", "runtime_errors"]
    assert text[1].split()[:3] == ["300", "6", f"{summaries[0].share:.0%}"]
    assert len(text) == 3


def test_a_journal_row_is_on_the_disk_when_append_returns(tmp_path):
    path = str(tmp_path / "j.csv")
    journal, opened = Journal.open(path, ["key", "world", "seed", "status", "detail", "digest"], resume=False)
    journal.append(["a b", "w", "1", "pass", "a, \"quoted\"\nsecond line", "d"])
    # one line per row, whatever a cell holds: a reader of the file after a kill splits it at newlines
    assert open(path, encoding="utf-8").read() == ("key,world,seed,status,detail,digest\n"
                                                   "a b,w,1,pass,\"a, \"\"quoted\"\" / second line\",d\n")
    journal.close()
    journal, opened = Journal.open(path, ["key", "world", "seed", "status", "detail", "digest"], resume=True)
    assert opened.rows == {"a b": ["a b", "w", "1", "pass", 'a, "quoted" / second line', "d"]} and not opened.torn
    journal.close()


def test_the_worked_example_of_the_docs_is_what_the_sweep_gives(tmp_path):
    """docs/sweeps.md's table, for near 100 (stuck in the dead end) and 300 (the shipped value)."""
    plan = prepare(load_sweep(os.path.join(ROOT, "sweeps", "wanderer_near.yaml")))
    assert len(plan.runs) == 400 and plan.worlds == ["arena", "maze", "rooms", "dead_end"]
    plan.runs = [r for r in plan.runs if r.key.startswith(("near=100 ", "near=300 "))]
    outcome = run_sweep(plan, str(tmp_path / "near.csv"), LocalBackend(2))
    got = {s.values["near"]: s for s in summarize(plan, outcome.rows) if s.runs}
    docs = open(os.path.join(ROOT, "docs", "sweeps.md"), encoding="utf-8").read().splitlines()
    for near in ("100", "300"):
        line = next(x for x in docs if x.split()[:1] == [near] and "%" in x)
        assert render(plan, [got[near]]).splitlines()[1].split() == line.split()
    stuck = read_table(str(tmp_path / "near.csv")).rows
    assert {r["detail"] for r in stuck if r["key"] == "near=100 world=dead_end seed=4"} == {
        "distance 228.6 mm (at least 1.00 m)"}
