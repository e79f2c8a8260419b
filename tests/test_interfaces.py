"""dock_interfaces messages build, carry the contract's fields and cross process boundaries."""

from __future__ import annotations

import math

from rclpy.serialization import deserialize_message, serialize_message

from dock_interfaces.msg import DockObservation, TrialEvent
from graph_harness import Graph, ROOT

TALKER = ROOT / 'tests' / 'probes' / 'observation_talker.py'


def test_dock_observation_fields() -> None:
    """DockObservation has the contract's fields with the contract's types."""
    fields = DockObservation.get_fields_and_field_types()
    assert fields['header'] == 'std_msgs/Header'
    assert fields['visible'] == 'boolean'
    assert fields['alpha'] == 'float'
    assert fields['distance'] == 'float'


def test_trial_event_fields_and_outcomes() -> None:
    """TrialEvent has the contract's fields and distinct named outcomes."""
    fields = TrialEvent.get_fields_and_field_types()
    assert fields['trial'] == 'uint32'
    assert fields['steps'] == 'uint32'
    assert fields['total_reward'] == 'float'
    assert fields['learning'] == 'boolean'
    outcomes = {TrialEvent.OUTCOME_STARTED, TrialEvent.OUTCOME_DOCKED,
                TrialEvent.OUTCOME_LEFT_STATE_SPACE, TrialEvent.OUTCOME_TIMED_OUT,
                TrialEvent.OUTCOME_INTERRUPTED, TrialEvent.OUTCOME_MISSED,
                TrialEvent.OUTCOME_RESET_FAILED}
    assert len(outcomes) == 7


def test_trial_event_serialises_round_trip() -> None:
    """A TrialEvent survives CDR serialisation unchanged."""
    event = TrialEvent(trial=7, outcome=TrialEvent.OUTCOME_DOCKED, steps=31,
                       total_reward=69.5, learning=True)
    back = deserialize_message(serialize_message(event), TrialEvent)
    assert back == event


def test_observation_published_across_processes(graph: Graph) -> None:
    """DockObservations from another process arrive in order with the values sent."""
    graph.start_python(TALKER)
    graph.wait_for_topics(['dock/observation'])
    msgs = graph.collect('dock/observation', DockObservation, 20)
    assert all(m.visible and m.header.frame_id == 'base_link' for m in msgs)
    for before, after in zip(msgs, msgs[1:]):
        step = math.degrees(after.alpha - before.alpha)
        assert math.isclose(step, 1.0, abs_tol=1e-3) or math.isclose(step, -159.0, abs_tol=1e-3)
        assert math.isclose(after.distance - before.distance, 0.01, abs_tol=1e-5) or (
            after.distance < before.distance)
