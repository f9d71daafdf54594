"""trials.csv is read strictly: a damaged file (cut short, a column or a field missing, a value that is no number,
an unknown ending) is refused naming the file and the line, never counted into a table."""

import pytest

from research.evaluate import stats
from research.evaluate.stats import TrialsFileError

ROWS = [{"model": "det_mph", "screw": 8, "seed": s, "success": s % 2 == 0, "success_strict": False,
         "reason": "converged" if s % 2 == 0 else "timeout", "ce_mm": 0.5 + s, "radial_mm": 0.25 * s,
         "ik_worst_um": 1.5} for s in range(3)]


def write(tmp_path, text: str):
    path = tmp_path / "trials.csv"
    path.write_text(text)
    return path


def test_a_whole_file_reads_back_typed(tmp_path):
    rows = stats.read_rows([write(tmp_path, stats.to_csv(ROWS))])
    assert [(r["screw"], r["success"], r["reason"]) for r in rows] == [(8, True, "converged"), (8, False, "timeout"),
                                                                        (8, True, "converged")]


@pytest.mark.parametrize("damage, message", [
    (lambda text: text[:-9], "line 4: the last line is cut short"),  # the last row cut mid-field
    (lambda text: text.rsplit(",", 3)[0] + "\n", "line 4: the row has"),  # the last row cut at a field boundary
    (lambda text: text.replace("radial_mm", "radial"), "columns missing: \\['radial_mm'\\]"),
    (lambda text: "", "columns missing"),
    (lambda text: text.splitlines(keepends=True)[0], "a header and no trials"),
    (lambda text: text.replace("0.5,0.0", "0.5,abc"), "line 2: could not convert"),
    (lambda text: text.replace("timeout", "stopped early"), "line 3: unknown reason 'stopped early'"),
    (lambda text: text.replace("det_mph,8,1,", "det_mph,,1,"), "line 3: empty fields \\['screw'\\]"),
    (lambda text: text.replace("True", "yes", 1), "line 2: success must be True or False"),
])
def test_a_damaged_file_is_refused_naming_file_and_line(tmp_path, damage, message):
    path = write(tmp_path, damage(stats.to_csv(ROWS)))
    with pytest.raises(TrialsFileError, match=message) as err:
        stats.read_rows([path])
    assert str(path) in str(err.value)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(TrialsFileError, match="not found"):
        stats.read_rows([tmp_path / "absent.csv"])


def test_labels_tell_two_trainings_of_one_model_apart(tmp_path):
    (tmp_path / "a").mkdir(), (tmp_path / "b").mkdir()
    paths = [write(tmp_path / d, stats.to_csv(ROWS)) for d in ("a", "b")]
    rows = stats.read_labelled_rows(paths, ["plain", "fovea"])
    assert [r["model"] for r in rows] == ["plain"] * 3 + ["fovea"] * 3
    assert [r["model"] for r in stats.read_labelled_rows(paths)] == ["det_mph"] * 6
    with pytest.raises(TrialsFileError, match="1 labels for 2 trials files"):
        stats.read_labelled_rows(paths, ["plain"])
