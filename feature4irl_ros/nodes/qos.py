"""Topic names and QoS profiles of every topic of the graph, chosen on purpose.

The names are relative: in the root namespace they resolve to ``/sim/state``, ``/irl/feature_set``,
...; under ``--ros-args -r __ns:=/robot1`` to ``/robot1/sim/state``, ... so graphs can run side by
side. Bags keep the root-namespace names (the layout of :mod:`feature4irl_ros.bags`).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE_TOPIC, ACTION_TOPIC, EPISODE_TOPIC = "sim/state", "sim/action", "demo/episode"
FEATURE_SET_TOPIC, REWARD_WEIGHTS_TOPIC, STATUS_TOPIC = "irl/feature_set", "irl/reward_weights", "irl/status"
# the reward a finished run hands on (IrlConfig.returned_reward), once, latched
LEARNED_REWARD_TOPIC = "irl/learned_reward"
JOINT_STATES_TOPIC = "joint_states"  # the ROS convention for a robot's sensor_msgs/JointState

# /sim/state and /sim/action run in lockstep: a lost message would stall or skip a step, so RELIABLE;
# VOLATILE because a late joiner must not act on an old state; depth 100 absorbs bursts of recording.
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
ACTION_QOS = STATE_QOS
# A MuJoCo simulator's joint state goes with every EnvState and is recorded beside it: the same profile.
JOINT_STATES_QOS = STATE_QOS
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
