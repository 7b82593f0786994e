"""ROS plumbing shared by every node: parameters, topics, messages, bags, harness."""
