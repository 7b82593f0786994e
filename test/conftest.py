"""Test configuration: DDS stays on loopback in a private domain before anything starts rclpy."""

import os
import tempfile

from biped_sim.ros.harness import GraphHarness, private_domain_id
import pytest

# Set at collection, before any test or fixture can start rclpy (importing it starts nothing).
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', private_domain_id())
# Nominal gaits are generated once per test session into a private cache.
os.environ.setdefault('BIPED_GARIC_CACHE', tempfile.mkdtemp(prefix='biped_garic_test_'))


@pytest.fixture
def harness():
    """Yield a fresh rclpy context and executor, torn down after the test."""
    with GraphHarness() as h:
        yield h
