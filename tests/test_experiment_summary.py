"""The experiment's summary page: a partial sweep says so, a complete one does not."""

import json

from agents.experiment import write_summary


def _summary(tmp_path, finished, total):
    (tmp_path / "timings.json").write_text(json.dumps({"commands": ["python train.py sweep sweeps/fair.yml"],
                                                       "trials": {"finished": finished, "total": total,
                                                                  "sweep": "sweeps/fair.yml"}}))
    return write_summary(tmp_path, "unused", []).read_text()


def test_a_partial_sweep_is_marked_with_its_counts(tmp_path):
    text = _summary(tmp_path, 12, 58)
    assert "**Partial:** 12 of the sweep's 58 trials had finished" in text
    assert "`python train.py sweep sweeps/fair.yml` runs the rest" in text


def test_a_complete_sweep_is_not_marked(tmp_path):
    assert "Partial" not in _summary(tmp_path, 58, 58)
