"""EpisodeRecorder on a real CartPole VecEnv with the learned reward: what it keeps and drops."""

from __future__ import annotations

import numpy as np

from feature4irl_ros.core.episode_recorder import EpisodeRecorder
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import make_reward_venv


def _recorder() -> EpisodeRecorder:
    features = FeatureSet.from_names(["s2^2"], state_dim=4, env_id="CartPole-v1")
    return EpisodeRecorder(make_reward_venv("CartPole-v1", features, np.array([-1.0]), n_envs=2))


def test_finished_episodes_hold_every_state_action_and_true_reward() -> None:
    recorder = _recorder()
    recorder.seed(3)
    recorder.start()
    obs = recorder.reset()
    first_states = np.array(obs, dtype=np.float64)
    finished = 0
    while finished < 3:
        _, rewards, dones, _ = recorder.step(np.ones(2, dtype=np.int64))  # always push right: falls fast
        assert np.all(rewards <= 0.0)  # the learner saw the learned reward -s2², not CartPole's +1
        finished += int(dones.sum())
    episodes = recorder.take(env_id="CartPole-v1")
    assert episodes is not None and len(episodes) == finished and episodes.env_id == "CartPole-v1"
    for episode in episodes:
        assert episode.actions is not None and episode.rewards is not None
        assert len(episode.states) == len(episode.actions) + 1  # the terminal observation is kept
        np.testing.assert_array_equal(episode.actions, 1.0)
        np.testing.assert_array_equal(episode.rewards, 1.0)  # CartPole's true reward, from the info
        assert episode.terminated and abs(episode.states[-1][2]) > 0.2  # it ended by falling past 12°
    # the first two to end are the two envs' first episodes, from the reset observations
    assert sorted(e.states[0].tolist() for e in episodes.episodes[:2]) == sorted(first_states.tolist())
    assert recorder.take() is None  # nothing is kept after take


def test_steps_before_start_and_episodes_still_running_are_dropped() -> None:
    recorder = _recorder()
    recorder.seed(0)
    recorder.reset()
    for _ in range(20):  # not recording: every episode here is forgotten
        recorder.step(np.ones(2, dtype=np.int64))
    recorder.start()
    for _ in range(3):  # no reset since start(): SB3 has not begun an episode the recorder can see whole
        recorder.step(np.ones(2, dtype=np.int64))
    assert recorder.take() is None
    recorder.start()
    recorder.reset()
    recorder.step(np.zeros(2, dtype=np.int64))  # one step of episodes that go on
    assert recorder.take() is None
