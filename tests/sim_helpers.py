"""What several graph tests do with a running sim_node."""

from __future__ import annotations

import math

from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import TRIAL_QOS

from graph_harness import Graph


def latest_truth(graph: Graph) -> DockObservation:
    """The newest ground truth after the ones already queued."""
    return graph.collect('sim/ground_truth', DockObservation, 2)[-1]


def start_with_square_on_the_left(graph: Graph, min_alpha_deg: float,
                                  resets: int = 20) -> DockObservation:
    """End trials on dock/trial until sim_node restarts the robot with alpha > min_alpha_deg."""
    trial = graph.publisher('dock/trial', TrialEvent, qos=TRIAL_QOS)
    truth = latest_truth(graph)
    for attempt in range(resets):
        if truth.alpha > math.radians(min_alpha_deg):
            return truth
        trial.publish(TrialEvent(trial=attempt + 1, outcome=TrialEvent.OUTCOME_TIMED_OUT))
        graph.spin_for(0.3)
        truth = latest_truth(graph)
    assert truth.alpha > math.radians(min_alpha_deg), (
        f'no start with alpha > {min_alpha_deg} deg in {resets} resets')
    return truth
