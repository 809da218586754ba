"""Writing evaluation outputs: atomic text/CSV/JSON files and the Table-1 Markdown layout."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from axionml.io.atomic import write_text_atomic as _write

#: Table-1 columns (paper order) then the threshold-free ones, with their Markdown headers.
TABLE_COLUMNS = (("accuracy", "Acc"), ("f1", "F1"), ("recall", "Recall"), ("fpr", "FPR"), ("auc", "AUC"),
                 ("tpr_at_fpr_5", "TPR@5%"))


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically under a unique temporary name (:mod:`axionml.io.atomic`):
    never a partial file, and concurrent writers of one path never collide."""
    return _write(Path(path), text)


def csv_text(rows: Sequence[Mapping[str, object]]) -> str:
    """CSV text of ``rows`` (header = keys of the first row, in order)."""
    buffer = io.StringIO()
    if rows:
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(v) for k, v in row.items()})
    return buffer.getvalue()


def _csv_value(value: object) -> object:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    return value


def write_csv_atomic(path: Path, rows: Sequence[Mapping[str, object]]) -> Path:
    """Write ``rows`` as CSV atomically."""
    return write_text_atomic(path, csv_text(rows))


def write_json_atomic(path: Path, payload: Mapping[str, object]) -> Path:
    """Write ``payload`` as indented JSON atomically (NaN written as null)."""
    return write_text_atomic(path, json.dumps(_json_safe(payload), indent=2) + "\n")


def _json_safe(value: object) -> object:
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _json_safe(value.item())
    return value


def _pct(value: object) -> str:
    if not isinstance(value, (int, float)) or math.isnan(float(value)):
        return "n/a"
    return f"{100 * float(value):.1f}%"


def markdown_table1(rows: Sequence[Mapping[str, object]], detectors: Sequence[str],
                    tier_labels: Mapping[str, str]) -> str:
    """Table 1 of the paper, one table per detector (a ``### <detector>`` heading above each).

    ``rows`` carry ``tier``, ``detector`` and the metric keys of :data:`TABLE_COLUMNS`;
    ``tier_labels`` maps tier name -> row label (e.g. ``"High (1.5–2.0)"``).
    """
    header = ["SNR tier", *(label for _, label in TABLE_COLUMNS)]
    by_key = {(str(r["tier"]), str(r["detector"])): r for r in rows}
    blocks = []
    for det in detectors:
        lines = [f"### {det}", "", "| " + " | ".join(header) + " |",
                 "|" + "|".join(["---"] + [":-:"] * (len(header) - 1)) + "|"]
        for tier, label in tier_labels.items():
            row = by_key.get((tier, det), {})
            cells = [label] + [("n/a" if key == "auc" and key not in row else
                                (f"{float(row[key]):.3f}" if key == "auc" and key in row else _pct(row.get(key))))
                               for key, _ in TABLE_COLUMNS]
            lines.append("| " + " | ".join(cells) + " |")
        blocks.append("\n".join(lines) + "\n")
    return "\n".join(blocks)


def markdown_bound_table(rows: Sequence[Mapping[str, object]], tier_labels: Mapping[str, str]) -> str:
    """Per tier: AUC and TPR at 5% FPR of network, optimal and peak search, and the network's AUC gap."""
    by_key = {(str(r["tier"]), str(r["detector"])): r for r in rows}
    lines = ["| SNR tier | AUC network | AUC optimal | AUC peak | ΔAUC | TPR@5% network | TPR@5% optimal "
             "| TPR@5% peak |", "|---|:-:|:-:|:-:|:-:|:-:|:-:|:-:|"]
    for tier, label in tier_labels.items():
        get = {det: by_key.get((tier, det), {}) for det in ("network", "optimal", "peak search")}
        auc = {d: float(r.get("auc", float("nan"))) for d, r in get.items()}
        tpr = {d: r.get("tpr_at_fpr_5") for d, r in get.items()}
        cells = [label, *(f"{auc[d]:.3f}" for d in get), f"{auc['network'] - auc['optimal']:+.3f}",
                 *(_pct(tpr[d]) for d in get)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
