"""Status codes of a filter step and of the friction estimator, and the info code of the
recovery: the same numbers in C (``SLIPGUARD_<NAME>``) and Python. No CasADi: the runtime
reads them."""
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


# info.active == this when the look-ahead filter commands its recovery policy (C:
# <P>ACTIVE_RECOVERY; 0 = inactive, 1 = the constraint bound or the output blends).
ACTIVE_RECOVERY = 2

# The friction estimator's status codes (C: <P>EST_<NAME>): (name, value, meaning).
EST_STATUS_CODES = (
    ("EST_OK", 0, "the measurement was used"),
    ("EST_ERR_NULL", 1, "a pointer argument was NULL"),
    ("EST_STARTED", 2, "first call after init: the state was started from this measurement"),
    ("EST_MEAS_NONFINITE", 3, "a measured entry is NaN or infinite: skipped, state untouched"),
    ("EST_MEAS_RANGE", 4, "the measurement is outside [limits]: skipped, state untouched"),
    ("EST_TICK_GAP", 5, "2..MAX_GAP periods since the last accepted call: predicted through, "
     "then used"),
    ("EST_TICK_RESET", 6, "a repeated or earlier tick, or a longer gap: restarted from this "
     "measurement, mu kept, its variance reset"),
    ("EST_NUMERIC", 7, "the update came out non-finite: skipped, state untouched"),
)
EstStatus = IntEnum("EstStatus", [(name, value) for name, value, _ in EST_STATUS_CODES])
