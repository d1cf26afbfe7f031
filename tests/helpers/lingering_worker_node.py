"""Child process: a node whose worker ends the job (``finish`` or an input error) and then lingers.

Usage: python lingering_worker_node.py {finish,error}. The worker prints ``worker ended`` 0.5 s after it
completed :attr:`JobNode.finished`; ``destroy_node`` prints ``destroyed``. The runner must wait for the
worker before it tears the node and its executor down (a worker still scheduling the future's done
callbacks on a destroyed executor crashed the selector once).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from feature4irl_ros.errors import InputError
from feature4irl_ros.nodes.runner import JobNode, run_node


class LingeringWorkerNode(JobNode):
    """Its one worker completes ``finished`` at once, then keeps running for 0.5 s."""

    def __init__(self, ending: str) -> None:
        super().__init__("lingering_worker_node")
        self.ending = ending
        self.start_worker(self.job, "lingering")

    def job(self) -> None:
        if self.ending == "error":
            self.finished.set_exception(InputError("bad input, on purpose"))
        else:
            self.finish(0)
        time.sleep(0.5)
        print("worker ended", flush=True)

    def destroy_node(self) -> None:
        print("destroyed", flush=True)
        super().destroy_node()


if __name__ == "__main__":
    run_node(lambda: LingeringWorkerNode(sys.argv[1]), None, "lingering_worker_node")
