"""The README's Python examples run as written (in a scratch folder)."""
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 2
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for block in blocks:              # later blocks use names from earlier ones
        exec(compile(block, str(README), "exec"), namespace)
    plan = namespace["plan"]
    assert abs(plan.exposure - 1.5492) < 1e-4 and abs(plan.trips_per_day - 5.5) < 1e-12
    assert len(namespace["df"]) == 100 * 100 * 3 * 3
    assert (tmp_path / "grid.parquet").is_file()
    assert namespace["best"].certificate["global"]
