"""Verification of planned motions: resampled limit checks, metrics, replays."""
