"""Status codes of a filter step: the same numbers in C (``SLIPGUARD_<NAME>``) and Python."""
from __future__ import annotations

from enum import IntEnum

# (name, value, meaning and fallback). The first failing check wins: a bad state (2..5), then
# non-finite terms (8), then a bad request (6, 7), then, for the scheduled filter only, the
# schedule (9). The scheduled filter also reports the schedule check on its own in
# ``info.schedule_status`` (OK or ERR_SCHEDULE_RANGE, made on every call), so a bad request and
# an out-of-range mu or V are both reported: status = ERR_REQUEST_*, schedule_status =
# ERR_SCHEDULE_RANGE. Independently of the status, ``info.clipped`` says the actuator box
# changed the request while the barrier was inactive (the output is still OK to command).
STATUS_CODES = (
    ("OK", 0, "the request was filtered"),
    ("ERR_NULL", 1, "a pointer argument was NULL; outputs zeroed where they exist"),
    ("ERR_STATE_NONFINITE", 2, "a state entry is NaN or infinite; request passed through"),
    ("ERR_SPEED_LOW", 3, "V below v_min; request passed through"),
    ("ERR_SIDESLIP_RANGE", 4, "|beta| >= pi/2; request passed through"),
    ("ERR_STATE_RANGE", 5, "V, |r|, |delta| or tau outside [limits]; request passed through"),
    ("ERR_REQUEST_NONFINITE", 6, "a request entry is NaN or infinite; replaced by 0, filtered"),
    ("ERR_REQUEST_RANGE", 7, "a request entry beyond its rate limit; clamped to it, filtered"),
    ("ERR_NUMERIC", 8, "the terms came out non-finite; request passed through"),
    ("ERR_SCHEDULE_RANGE", 9, "scheduled filter: V or mu outside the fitted range (or mu "
     "non-finite); filtered with mu held at the range's edge (the lowest if non-finite)"),
)

Status = IntEnum("Status", [(name, value) for name, value, _ in STATUS_CODES])
Status.__doc__ = "Status of a filter step (0 = OK); see STATUS_CODES for each fallback."

# Statuses after which the output was still filtered (the request itself was repaired).
FILTERED = frozenset({Status.OK, Status.ERR_REQUEST_NONFINITE, Status.ERR_REQUEST_RANGE,
                      Status.ERR_SCHEDULE_RANGE})


def describe(status: int) -> str:
    """'NAME: meaning' for a status value."""
    for name, value, meaning in STATUS_CODES:
        if value == status:
            return f"{name}: {meaning}"
    return f"unknown status {status}"
