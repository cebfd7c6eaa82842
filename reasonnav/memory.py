"""Process memory settings for long simulated episodes.

An episode allocates and frees large buffers over and over: camera frames, depth images, map
crops, and above all the OCR detector's feature maps (hundreds of megabytes for a full-resolution
frame). glibc's allocator raises its mmap threshold each time such a block is freed, so later
blocks of that size come from the heap and the process keeps their pages after freeing them:
peak RSS of a hospital episode grew from about 360 MB after the first OCR call to 530-545 MB.
:func:`tune_malloc` fixes the mmap threshold (blocks of 1 MiB and more are mapped and returned
to the system when freed) and trims the heap above 128 KiB of free space. Measured on h01 at
160x120: peak RSS 459 MB instead of 531-544 MB (``reasonnav bench sim`` reports it per case).

The mmap threshold was 128 KiB until the fifth speed pass (issue 11): every freed block of
128 KiB-1 MiB (map windows, inflation and frontier crops, detector masks) was then unmapped and
its pages faulted in afresh on the next allocation. On h01, 1 MiB took 1.9 million minor page
faults to 0.6 million and system time from 3.1-3.4 s to 1.3-1.6 s, at the same peak RSS within
this machine's run-to-run spread (486-538 MB at 128 KiB, 503-518 MB at 1 MiB, seven and four runs).

It acts only on glibc (Linux); elsewhere, or with ``REASONNAV_MALLOC=default`` in the environment,
it does nothing and says so in its return value.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

#: glibc's mallopt parameter numbers (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3

#: Bytes: blocks this large are mmapped (and unmapped on free).
THRESHOLD = 1024 * 1024

#: Bytes: free heap above this much at the top is returned to the system.
TRIM = 128 * 1024

_applied: str | None = None


def tune_malloc(threshold: int = THRESHOLD, trim: int = TRIM) -> str:
    """Fix glibc's mmap and trim thresholds for this process (idempotent).

    Args:
        threshold: bytes, the mmap threshold.
        trim: bytes, the trim threshold.

    Returns:
        What was done: ``"glibc mmap threshold 1048576, trim threshold 131072"``,
        ``"off (REASONNAV_MALLOC=default)"`` or ``"unavailable (...)"``.
    """
    global _applied
    if _applied is not None:
        return _applied
    if os.environ.get("REASONNAV_MALLOC", "").strip().lower() == "default":
        _applied = "off (REASONNAV_MALLOC=default)"
        return _applied
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError) as exc:
        _applied = f"unavailable ({type(exc).__name__})"
        return _applied
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    ok = mallopt(_M_MMAP_THRESHOLD, int(threshold)) == 1 and mallopt(_M_TRIM_THRESHOLD, int(trim)) == 1
    _applied = (f"glibc mmap threshold {int(threshold)}, trim threshold {int(trim)}" if ok
                else "unavailable (mallopt refused)")
    return _applied
