"""A recorded bag replayed through perception_node gives the observations the bag recorded."""

from __future__ import annotations

import math

from dock_interfaces.msg import DockObservation

from dock_sim.bags import read_bag, typestore
from graph_harness import Graph, ROOT

BAG = ROOT / 'bags' / 'docking_trial'


def test_replayed_images_give_the_recorded_observations(graph: Graph) -> None:
    """perception_node on replayed images reproduces the bag's dock/observation, stamp by stamp."""
    store = typestore()
    recorded = {}
    for m in read_bag(BAG, ['/dock/observation'], store=store):
        obs = store.deserialize_cdr(m.data, m.msgtype)
        recorded[(obs.header.stamp.sec, obs.header.stamp.nanosec)] = obs
    assert len(recorded) > 50
    graph.start('dock_perception', 'perception_node', params={'use_sim_time': True})
    observed = graph.subscribe('dock/observation', DockObservation, qos=500)
    graph.spin_for(1.0)
    replay = graph.start('dock_sim', 'bag_replay', params={
        'bag': str(BAG), 'rate': 2.0, 'clock': True,
        'topics': "['/camera/image_raw', '/camera/camera_info', '/clock']"})
    assert replay.wait(60.0) == 0, replay.log()
    graph.spin_for(1.0)
    matched = 0
    for obs in observed:
        key = (obs.header.stamp.sec, obs.header.stamp.nanosec)
        if key not in recorded:
            continue
        matched += 1
        before = recorded[key]
        assert obs.visible == before.visible
        assert math.isclose(obs.alpha, before.alpha, abs_tol=1e-4)
        assert math.isclose(obs.distance, before.distance, abs_tol=1e-4)
    assert matched >= 0.8 * len(recorded), (matched, len(recorded), len(observed))
