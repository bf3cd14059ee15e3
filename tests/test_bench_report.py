"""`make bench` rewrites docs/benchmarks.md but keeps the sections other commands measured."""

from bench.__main__ import kept_sections


def test_the_cold_start_section_survives_a_new_benchmark_report(tmp_path):
    report = tmp_path / "benchmarks.md"
    assert kept_sections(report) == ""  # no report yet
    report.write_text("# Benchmarks\n\n## Throughput\nold rates\n\n## Cold start\n\n| run | wall |\n| 1st | 732 s |\n")
    assert kept_sections(report) == "\n## Cold start\n\n| run | wall |\n| 1st | 732 s |\n"
    report.write_text("# Benchmarks\n\n## Throughput\nold rates\n")
    assert kept_sections(report) == ""
