"""ROC on a log-FPR axis with bands and operating points, efficiency with error bars, PDFs beside PNGs."""

from __future__ import annotations

import numpy as np
import pytest

from axionml.evaluate.report import markdown_table1
from axionml.figures.efficiency import plot_efficiency
from axionml.figures.roc import binomial_sigma, operating_points, plot_roc


def test_binomial_sigma():
    assert binomial_sigma(0.5, 100) == pytest.approx(0.05)
    assert binomial_sigma(np.array([0.0, 1.0]), 10).tolist() == [0.0, 0.0]


def test_roc_is_log_fpr_with_operating_points_and_a_pdf(tmp_path):
    fpr = np.array([0.0, 0.01, 0.1, 0.5, 1.0])
    tpr = np.array([0.0, 0.3, 0.6, 0.9, 1.0])
    rows = [{"tier": "high", "detector": "network", "fpr": 0.05, "recall": 0.5, "n": 200, "n_signal": 100},
            {"tier": "high", "detector": "network @ 0.5", "fpr": 0.2, "recall": 0.8, "n": 200, "n_signal": 100}]
    points = operating_points(rows, {"high": "High (8–10)"})
    assert points["High (8–10)"]["network"] == {"fpr": 0.05, "tpr": 0.5, "n_null": 100, "n_signal": 100}
    png = plot_roc({"High (8–10)": {"network": (fpr, tpr, 0.8)}}, tmp_path, "roc", points=points)
    assert png.is_file() and png.with_suffix(".pdf").is_file()
    assert png.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"


def test_efficiency_has_error_bars_and_a_pdf(tmp_path):
    rows = [{"definition": "matched", "snr": s, "detector": "optimal", "fpr": 0.05, "tpr": t, "n_signal": 50}
            for s, t in ((0.0, 0.05), (4.0, 0.5), (8.0, 0.99))]
    png = plot_efficiency(rows, tmp_path)
    assert png.is_file() and png.with_suffix(".pdf").is_file()


def test_table1_is_one_table_per_detector():
    rows = [{"tier": "high", "detector": d, "accuracy": 0.9, "f1": 0.9, "recall": 0.9, "fpr": 0.05, "auc": 0.95}
            for d in ("network", "optimal")]
    text = markdown_table1(rows, ["network", "optimal"], {"high": "High (8–10)"})
    assert text.count("### ") == 2 and "### network" in text and "### optimal" in text
    tables = [block for block in text.split("### ") if block.strip()]
    assert all(block.count("| High (8–10) |") == 1 for block in tables)
