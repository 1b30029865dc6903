"""The README's promises: two Quickstart commands, and a comparison table that is the
committed study's own output."""

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_quickstart_has_exactly_two_commands():
    section = README.split("## Quickstart", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S).group(1)
    commands = [line for line in block.splitlines() if line.strip()]
    assert len(commands) == 2
    assert "scara-ocp study problems/seed_standard_cycle.toml" in commands[0]
    assert "pytest" in commands[1] and ".[test]" in commands[1]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert 'pip install --quiet ".[test]"' in ci and "python -m pytest" in ci


def test_comparison_table_matches_the_committed_summary():
    summary = json.loads((ROOT / "results" / "seed_standard_cycle" / "summary.json")
                         .read_text(encoding="utf-8"))["methods"]
    table = README.split("## The seed standard cycle", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| ") and "---" not in line]
    seen = 0
    for row in rows[1:]:
        cells = [c.strip().strip("*") for c in row.strip("|").split("|")]
        method = cells[0].split(" ")[0].strip("*")
        if method in summary:
            assert float(cells[1]) == round(summary[method]["duration_s"], 4), method
            seen += 1
    assert seen >= 6
