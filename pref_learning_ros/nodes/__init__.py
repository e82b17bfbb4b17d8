"""The rclpy nodes: planner, learner and user proxy (thin wiring around the core)."""
