"""Benchmarks (not tests): ``python -m bench [frames|kinematics|workspace] [--quick]``."""
