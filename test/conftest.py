"""Test configuration: DDS stays on loopback in a private domain before anything starts rclpy."""

import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))

import pytest  # noqa: E402

from biped_sim.harness import GraphHarness  # noqa: E402


@pytest.fixture
def harness():
    """A fresh rclpy context and executor, torn down after the test."""
    with GraphHarness() as h:
        yield h
