"""Where the benchmarks put their results: ``<out>/<name>.json`` and ``<out>/<name>.md``."""

from __future__ import annotations

import json
from pathlib import Path


def write_results(out, name, results, markdown):
    """Write the results as JSON and as the Markdown report ``markdown(results)``, print the report."""
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / f"{name}.json").write_text(json.dumps(results, indent=2))
    report = markdown(results)
    (out_dir / f"{name}.md").write_text(report)
    print(report)
    return results
