"""Inverse kinematics: planar-SCARA layout detection, closed form and numerical IK."""
