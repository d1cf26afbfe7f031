"""QoS profiles of every topic of the graph, chosen on purpose.

(Lead's note to helper NODES: the selector/irl nodes and the pipeline import these names —
STATE_QOS, ACTION_QOS, EPISODE_QOS, LATCHED_QOS, STATUS_QOS. Keep them; extend freely.)
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# /sim/state and /sim/action run in lockstep: a lost message would stall or skip a step, so RELIABLE;
# VOLATILE because a late joiner must not act on an old state; depth 100 absorbs bursts of recording.
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
ACTION_QOS = STATE_QOS
# Episode summaries are recorded into bags: RELIABLE so none is lost.
EPISODE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
# The current FeatureSet and RewardWeights are state, not events: TRANSIENT_LOCAL keeps the last
# one for subscribers that start later (a dashboard, the simulator), depth 1 = only the newest.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Progress reports: RELIABLE so a progress display sees every epoch; no history for late joiners.
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
