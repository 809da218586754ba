"""Each log line once on the console (Lightning prints its own), every line in the file log."""

from __future__ import annotations

import io
import logging

import pytest

from axionml.logs import SkipPrintedRecords, print_each_line_once


@pytest.fixture
def root_handlers(tmp_path):
    """The root logger with one console and one file handler (as Hydra's job logging sets up)."""
    root = logging.getLogger()
    saved, level = root.handlers[:], root.level
    console, log_file = io.StringIO(), tmp_path / "train.log"
    root.handlers = [logging.StreamHandler(console), logging.FileHandler(log_file)]
    root.setLevel(logging.INFO)
    yield console, log_file
    for handler in root.handlers:
        handler.close()
    root.handlers, root.level = saved, level


def test_lightning_lines_are_printed_once_and_kept_in_the_file(root_handlers):
    pytest.importorskip("lightning")
    import lightning  # noqa: F401 - importing attaches Lightning's own console handler

    console, log_file = root_handlers
    own = [h for h in logging.getLogger("lightning").handlers if isinstance(h, logging.StreamHandler)]
    assert own, "lightning no longer attaches a console handler; print_each_line_once may be unneeded"
    own_stream = io.StringIO()
    saved_streams = [h.setStream(own_stream) for h in own]
    try:
        print_each_line_once()
        print_each_line_once()  # idempotent
        logging.getLogger("lightning.pytorch.utilities.rank_zero").info("GPU available: False")
        logging.getLogger("axionml.data.build").info("building a curve set")
    finally:
        for handler, stream in zip(own, saved_streams):
            handler.setStream(stream)
    assert own_stream.getvalue().count("GPU available") == 1       # Lightning's handler
    assert "GPU available" not in console.getvalue()                  # not again by the root's console
    assert console.getvalue().count("building a curve set") == 1     # axionml lines: the root prints them
    text = log_file.read_text()
    assert "GPU available" in text and "building a curve set" in text
    assert sum(isinstance(f, SkipPrintedRecords) for f in logging.getLogger().handlers[0].filters) == 1


def test_a_logger_that_does_not_propagate_stops_the_search(root_handlers):
    console, _ = root_handlers
    print_each_line_once()
    parent = logging.getLogger("i8test.parent")
    parent.addHandler(logging.StreamHandler(io.StringIO()))
    child = logging.getLogger("i8test.parent.child")
    try:
        child.propagate = False   # its records never reach the root: the filter is not asked
        assert SkipPrintedRecords().filter(logging.LogRecord(child.name, logging.INFO, "", 0, "x", None, None))
        child.propagate = True
        assert not SkipPrintedRecords().filter(logging.LogRecord(child.name, logging.INFO, "", 0, "x", None, None))
    finally:
        parent.handlers.clear()


def test_adverts_are_dropped_and_each_warning_is_shown_once(root_handlers):
    import warnings

    console, _ = root_handlers
    shown = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda message, *args, **kwargs: shown.append(str(message))
        print_each_line_once()
        logging.getLogger("axionml.test").info("💡 Tip: try installing something")
        logging.getLogger("axionml.test").info("`Trainer(limit_val_batches=1.0)` was configured so 100% of the batches "
                                               "will be used..")
        logging.getLogger("axionml.test").info("a real line")
        for _ in range(3):
            warnings.warn("the same warning", UserWarning, stacklevel=1)
            warnings.filterwarnings("ignore", message="unrelated")   # what resets Python's own memory
        warnings.warn("another warning", UserWarning, stacklevel=1)
    assert console.getvalue() == "a real line\n"
    assert shown == ["the same warning", "another warning"]
