"""reports.campaign.progress: the progress line of long runs."""

from __future__ import annotations

import io

from reports.campaign.progress import Progress, format_duration


def test_progress_is_quiet_off_a_terminal_except_the_summary():
    quiet = io.StringIO()
    with Progress(5, desc="q", skipped=2, stream=quiet) as bar:
        bar.update(2)
        bar.update(1, failed=1)
    assert quiet.getvalue().count("\n") == 1
    assert quiet.getvalue().startswith("q: done: 5 tasks, 3 run, 2 skipped (already in CSV), 1 failed in ")

    live = io.StringIO()
    with Progress(4, desc="live", stream=live, enabled=True) as bar:
        bar.update(4)
    assert "\rlive: 4/4 [" in live.getvalue() and "100%" in live.getvalue()


def test_format_duration():
    assert (format_duration(5), format_duration(65.4), format_duration(3600 + 61)) == ("0:05", "1:05", "1:01:01")
    assert format_duration(float("inf")) == format_duration(float("nan")) == format_duration(-1) == "?"
