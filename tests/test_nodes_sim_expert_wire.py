"""The lockstep loop's CDR field readers against rclpy's own (de)serialisation."""

from __future__ import annotations

import itertools

import pytest


def test_state_and_action_heads_match_rclpy_serialisation() -> None:
    from feature4irl_msgs.msg import Action, EnvState
    from rclpy.serialization import serialize_message

    from feature4irl_ros.nodes.wire import decode_action_head, decode_state_head

    # string and sequence lengths that shift every later field through each alignment case
    for frame, env_id, n_obs, n_act, fs_id, term, trunc in itertools.product(
            ["", "a", "abcd", "abcdefg"], ["", "Ab", "CartPole-v1"], [0, 1, 3, 4], [0, 1, 2],
            ["", "x", "0123456789abcdef"], [False, True], [False, True]):
        msg = EnvState(env_id=env_id, episode=7, step=123_456, observation=[0.1 * i - 1 for i in range(n_obs)],
                       action=[2.5 * i for i in range(n_act)], reward=1.5, learned_reward=float("nan"),
                       feature_set_id=fs_id, reset_seed=-3, terminated=term, truncated=trunc)
        msg.header.frame_id = frame
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_123, 456_789_012
        head = decode_state_head(serialize_message(msg))
        assert head == (env_id, 7, 123_456, tuple(msg.observation), term, trunc, 1_700_000_123_456_789_012)
    for frame, n in itertools.product(["", "ab", "abc", "abcde"], [0, 1, 2, 5]):
        action = Action(episode=3, step=9, data=[float(i) for i in range(n)])
        action.header.frame_id = frame
        assert decode_action_head(serialize_message(action)) == (3, 9, tuple(action.data))


def test_malformed_bytes_raise_wire_error() -> None:
    from feature4irl_msgs.msg import EnvState
    from rclpy.serialization import serialize_message

    from feature4irl_ros.nodes.wire import WireError, decode_action_head, decode_state_head

    cdr = serialize_message(EnvState(env_id="CartPole-v1", observation=[1.0, 2.0, 3.0, 4.0]))
    with pytest.raises(WireError, match="truncated EnvState"):
        decode_state_head(cdr[:40])
    with pytest.raises(WireError, match="encapsulation"):
        decode_state_head(b"\x00\x07" + cdr[2:])
    with pytest.raises(WireError, match="too short"):
        decode_action_head(b"\x00\x01\x00\x00")
