"""Procedural action generator, Kinect v1 error simulator and paper splits."""

__all__ = []
