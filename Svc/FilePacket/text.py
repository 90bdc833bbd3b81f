"""Fitting names and reasons into the bounded strings of events."""
from __future__ import annotations


def fit(text: str, size: int) -> str:
    """`text` cut to at most `size` UTF-8 bytes on a character boundary.

    F Prime truncates an event's string arguments; the Fw codec refuses a string
    longer than its size, so a component cuts one first rather than fail to report.
    """
    data = text.encode("utf-8")
    if len(data) <= size:
        return text
    return data[:size].decode("utf-8", errors="ignore")
