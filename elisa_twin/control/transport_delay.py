"""Transport delay of the RT computer (§2.4): the command computed at tick k is applied at tick k + n.

A FIFO of n controller periods; n = 0 passes the value through. The paper adds "a simple transport
delay model ... to represent the effects of the computational time".
"""

from __future__ import annotations

from collections import deque


class TransportDelay:
    def __init__(self, periods: int, initial: float = 0.0):
        if periods < 0:
            raise ValueError(f"transport delay must be >= 0 periods, got {periods}")
        self.periods = periods
        self.reset(initial)

    def reset(self, initial: float = 0.0) -> None:
        self._fifo = deque([initial] * self.periods, maxlen=self.periods + 1)

    def push(self, value: float) -> float:
        """Store this tick's value and return the one due now."""
        self._fifo.append(value)
        return self._fifo.popleft()
