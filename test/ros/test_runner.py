"""``run_node``: SIGINT ends a node cleanly, never in the middle of its own bookkeeping."""

from __future__ import annotations

import subprocess
import sys

# A node whose timer callback sends itself SIGINT and then goes on (as a simulator goes on
# counting the message it has just published): Python's default handler would raise
# KeyboardInterrupt at the next bytecode, before the marker is printed.
NODE = r'''
import os, signal
from rclpy.node import Node
from inertia_lab.ros.runner import run_node

class Probe(Node):
    def __init__(self):
        super().__init__('sigint_probe')
        self.create_timer(0.05, self.tick)
        self.done = False

    def tick(self):
        if self.done:
            return
        self.done = True
        os.kill(os.getpid(), signal.SIGINT)
        print('COUNTED AFTER SIGINT', flush=True)

    def close(self):
        print('CLOSED', flush=True)

raise SystemExit(run_node(Probe, ['sigint_probe'], 'sigint_probe'))
'''


def test_sigint_lets_the_callback_finish_then_the_node_closes_cleanly() -> None:
    proc = subprocess.run([sys.executable, '-c', NODE], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ['COUNTED', 'AFTER', 'SIGINT', 'CLOSED'], proc.stderr
