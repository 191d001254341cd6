"""The chunked-draws runner (nsrt_sim.jobs.chunks) on a toy study of two tables whose
values are closed forms of the draw index: chunk ranges, the tables written and read back,
resume, refusals, the notes, Ctrl-C keeping the finished chunks."""

import itertools
from dataclasses import replace

import numpy as np
import pytest

from nsrt_sim.jobs import chunks, store


class ToyError(ValueError):
    pass


#: Rows per draw of table "a" (table "b" has one).
ROWS_A = 3


def toy_compute(scale: float, bounds: tuple[int, int]) -> dict:
    """Table "a": x = scale * draw + row (ROWS_A rows a draw); table "b": y = draw**2."""
    d = np.arange(*bounds, dtype=np.int64)
    a = {"draw": np.repeat(d, ROWS_A),
         "x": scale * np.repeat(d, ROWS_A) + np.tile(np.arange(ROWS_A), d.size)}
    return {"a": a, "b": {"draw": d, "y": (d ** 2).astype(float)}, "cpu_s": 0.25}


def _toy(scale: float = 2.0, seed: int = 1) -> chunks.ChunkedStudy:
    return chunks.ChunkedStudy({"seed": seed, "scale": scale},
                               {"a": (("draw", "x"), ROWS_A), "b": (("draw", "y"), 1)},
                               toy_compute, scale, ToyError, "toy",
                               {"seed": "the seed"})


def _run(study, out, draws, **kw):
    return chunks.run_chunks(study, out, draws, progress=False, **kw)


def _parts(out):
    return sorted(p.relative_to(out).as_posix() for p in (out / "draws").rglob("*.parquet"))


@pytest.mark.parametrize("draws, size, covered", [
    (10, 3, []), (10, 3, [(3, 5)]), (10, 4, [(0, 2), (8, 10)]), (7, 10, [(2, 3), (5, 6)]),
    (5, 1, [(0, 5)]), (12, 5, [(6, 9), (1, 2)])])
def test_chunk_ranges_cover_the_rest_once(draws, size, covered):
    todo = chunks.chunk_ranges(draws, size, covered)
    # Every draw not covered lies in exactly one chunk, no covered draw in any.
    got = sorted(itertools.chain.from_iterable(range(a, b) for a, b in todo))
    done = set(itertools.chain.from_iterable(range(a, b) for a, b in covered))
    assert got == [d for d in range(draws) if d not in done]
    assert todo == sorted(todo) and all(1 <= b - a <= size for a, b in todo)


def test_chunk_ranges_example():
    # Counted by hand: 0..2 before the covered 3..4, then 5..7 and 8..9 after it.
    assert chunks.chunk_ranges(10, 3, [(3, 5)]) == [(0, 3), (5, 8), (8, 10)]


def test_run_writes_each_table_and_reads_it_back(tmp_path):
    study = _toy()
    r = _run(study, tmp_path, 7, chunk_size=3)
    assert r.computed == [(0, 3), (3, 6), (6, 7)] and r.kept == []
    assert _parts(tmp_path) == [f"draws/{t}/part-{lo:09d}-{hi - 1:09d}.parquet"
                                for t in "ab" for lo, hi in r.computed]
    run = r.run
    assert (run["chunks_computed"], run["chunks_resumed"], run["draws_computed"]) == (3, 0, 7)
    assert run["worker_cpu_time_s"] == 3 * 0.25 and run["chunk_size"] == 3
    a = chunks.read_chunks(study, tmp_path, "a", 7)
    d = np.repeat(np.arange(7), ROWS_A)
    np.testing.assert_array_equal(a["draw"], d)
    np.testing.assert_array_equal(a["x"], 2.0 * d + np.tile(np.arange(ROWS_A), 7))
    b = chunks.read_chunks(study, tmp_path, "b", 7, ["y"])
    assert list(b) == ["y"] and np.array_equal(b["y"], np.arange(7.0) ** 2)


def test_resume_keeps_chunks_whose_tables_are_all_there(tmp_path):
    study = _toy()
    _run(study, tmp_path, 9, chunk_size=3)
    (tmp_path / "draws" / "b" / "part-000000003-000000005.parquet").unlink()
    (tmp_path / "draws" / "a" / "part-000000006-000000008.parquet").write_bytes(b"junk")
    notes = []
    r = _run(study, tmp_path, 12, chunk_size=3, resume=True, log=notes.append)
    # Chunk 3..5 lost a table and 6..8 is damaged: both are recomputed with the new 9..11.
    assert r.kept == [(0, 3)] and r.computed == [(3, 6), (6, 9), (9, 12)]
    assert len(notes) == 1 and notes[0].startswith(
        "recomputing: damaged chunk part-000000006-000000008.parquet does not open")
    assert len(_parts(tmp_path)) == 8
    np.testing.assert_array_equal(chunks.read_chunks(study, tmp_path, "b", 12)["y"],
                                  np.arange(12.0) ** 2)


def test_without_resume_every_chunk_is_recomputed(tmp_path):
    study = _toy()
    _run(study, tmp_path, 6, chunk_size=3)
    r = _run(study, tmp_path, 4, chunk_size=2)
    assert r.kept == [] and r.computed == [(0, 2), (2, 4)]
    assert len(_parts(tmp_path)) == 4  # the files of the 6-draw run are gone


def test_resume_with_fewer_draws_is_refused_and_deletes_nothing(tmp_path):
    study = _toy()
    _run(study, tmp_path, 6, chunk_size=3)
    before = _parts(tmp_path)
    with pytest.raises(ToyError, match=r"^--resume --draws 4: .* draws up to 5; give "
                                       r"--draws 6 or more to keep them"):
        _run(study, tmp_path, 4, chunk_size=3, resume=True)
    assert _parts(tmp_path) == before


def test_chunks_of_another_study_are_named_once_and_replaced(tmp_path):
    _run(_toy(seed=1), tmp_path, 6, chunk_size=3)
    notes = []
    other = _toy(seed=2)
    r = _run(other, tmp_path, 6, chunk_size=3, resume=True, log=notes.append)
    assert r.kept == [] and len(r.computed) == 2
    # Two chunks (draws 0..2 and 3..5), each a file in both tables.
    assert notes == [f"recomputing: the 2 chunk(s) in {tmp_path / 'draws'} are of another "
                     "study (the seed differs); they are replaced"]
    # A field without a name in key_names is named as it is.
    notes = []
    _run(replace(other, key={"seed": 2, "scale": 3.0}), tmp_path, 6, chunk_size=3,
         resume=True, log=notes.append)
    assert "(scale differs)" in notes[0]


@pytest.mark.parametrize("draws, size, match", [
    (0, 3, r"^--draws must be an integer >= 1, got 0$"),
    (True, 3, r"^--draws must be an integer >= 1, got True$"),
    (5, 2.0, r"^--chunk-size must be an integer >= 1, got 2.0$")])
def test_bad_counts_raise_the_studys_error(tmp_path, draws, size, match):
    with pytest.raises(ToyError, match=match):
        _run(_toy(), tmp_path, draws, chunk_size=size)
    assert not tmp_path.joinpath("draws").exists()


def test_before_start_refuses_before_any_file_is_deleted(tmp_path):
    study = _toy()
    _run(study, tmp_path, 6, chunk_size=3)
    before = _parts(tmp_path)

    def refuse():
        raise ToyError("no room")

    with pytest.raises(ToyError, match="no room"):
        _run(study, tmp_path, 6, chunk_size=2, before_start=refuse)
    assert _parts(tmp_path) == before


def test_interrupt_keeps_the_finished_chunks(tmp_path, monkeypatch):
    study = _toy()
    real, written = store.write_chunk, []

    def write_then_interrupt(path, columns, key):
        real(path, columns, key)
        written.append(path)
        if len(written) == 2:  # both tables of the first chunk
            raise KeyboardInterrupt

    monkeypatch.setattr(store, "write_chunk", write_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        _run(study, tmp_path, 9, chunk_size=3)
    monkeypatch.setattr(store, "write_chunk", real)
    assert _parts(tmp_path) == ["draws/a/part-000000000-000000002.parquet",
                                "draws/b/part-000000000-000000002.parquet"]
    r = _run(study, tmp_path, 9, chunk_size=3, resume=True)
    assert r.kept == [(0, 3)] and r.computed == [(3, 6), (6, 9)]


def test_read_chunks_names_a_missing_draw(tmp_path):
    study = _toy()
    _run(study, tmp_path, 6, chunk_size=3)
    (tmp_path / "draws" / "a" / "part-000000003-000000005.parquet").unlink()
    with pytest.raises(ToyError, match=r"the a table covers 3 of 6 draws$"):
        chunks.read_chunks(study, tmp_path, "a", 6)
