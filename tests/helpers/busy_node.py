"""Child process: a node whose timer callback keeps the CPU busy, served by the nodes' own runner.

Usage: python busy_node.py CALLBACK_SECONDS [--publish]. Prints ``started K`` / ``finished K`` per
callback and, from ``close``, ``closed started=N finished=M``. With ``--publish`` the callback
publishes on ``busy`` all the time it runs, as the simulator re-sends its state, so a signal's
shutdown lands on a publish.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from std_msgs.msg import Empty

from feature4irl_ros.nodes.runner import JobNode, run_node


class BusyNode(JobNode):
    """Each timer callback spins for ``seconds`` (a stand-in for writing one episode to a bag)."""

    def __init__(self, seconds: float, publish: bool) -> None:
        super().__init__("busy_node")
        self.seconds = seconds
        self.publisher = self.create_publisher(Empty, "busy", 10) if publish else None
        self.started = self.finished_callbacks = 0
        self.create_timer(0.01, self.on_timer)

    def on_timer(self) -> None:
        self.started += 1
        print(f"started {self.started}", flush=True)
        end = time.monotonic() + self.seconds
        while time.monotonic() < end:
            if self.publisher is not None:
                self.publisher.publish(Empty())
        self.finished_callbacks += 1
        print(f"finished {self.finished_callbacks}", flush=True)

    def close(self) -> None:
        print(f"closed started={self.started} finished={self.finished_callbacks}", flush=True)


def main() -> None:
    seconds, publish = float(sys.argv[1]), "--publish" in sys.argv[2:]
    run_node(lambda: BusyNode(seconds, publish), [a for a in sys.argv[2:] if a != "--publish"], "busy_node")


if __name__ == "__main__":
    main()
