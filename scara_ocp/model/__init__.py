"""The robot model: robot files, Robot, kinematics, dynamics, reference engines, exports."""
