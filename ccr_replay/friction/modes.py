"""Contact-mode (stick/slip) classifier and wall detection, thesis §3.1 and DESIGN §6.

A contact "may slide" in a direction when the measured wrench is within `margin` of (or past) a
constraint of that direction: slack s = max_k (a_k·w − b_k) ≥ −margin on unit-normal rows. The
call is latched for `latch` seconds of log time after its last trigger. The classifier is
deliberately conservative: calling a slide a stick is the costly error (§3.1).

Mode names follow ccr_msgs/ContactState: "none", "stick", "slide_positive", "slide_negative".
"""

from __future__ import annotations

import math

__all__ = ["MODES", "SlipLatch", "detect_walls"]

MODES = ("none", "stick", "slide_positive", "slide_negative")


class SlipLatch:
    """Latched two-direction slip call for one contact.

    `update(t, slack_pos, slack_neg)` → "stick", "slide_positive" or "slide_negative". When both
    directions are active, the one triggered last wins; at a tie, the larger slack.
    """

    def __init__(self, margin: float, latch: float):
        self.margin = float(margin)
        self.latch = float(latch)
        self._last = [-math.inf, -math.inf]
        self._slack = [-math.inf, -math.inf]

    def reset(self) -> None:
        """Forget any latched call."""
        self._last = [-math.inf, -math.inf]
        self._slack = [-math.inf, -math.inf]

    def update(self, t: float, slack_pos: float, slack_neg: float) -> str:
        """Classify at log time t [s] with the two slacks [N]."""
        for i, s in enumerate((slack_pos, slack_neg)):
            if s >= -self.margin:
                self._last[i] = t
                self._slack[i] = s
        active = [t - last <= self.latch for last in self._last]
        if not (active[0] or active[1]):
            return "stick"
        if active[0] and active[1]:
            if self._last[0] != self._last[1]:
                pos = self._last[0] > self._last[1]
            else:
                pos = self._slack[0] >= self._slack[1]
        else:
            pos = active[0]
        return "slide_positive" if pos else "slide_negative"


def detect_walls(slack_pos: float, slack_neg: float, violation: float) -> tuple[bool, bool]:
    """Wall contact from frozen ground rows: (left, right).

    A "slides +x" row violated by more than `violation` [N] means something other than ground
    friction holds the object back on its +x side: a wall on the right; "slides −x": on the left.
    """
    return slack_neg > violation, slack_pos > violation
