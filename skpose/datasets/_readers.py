"""Readers for real skeleton and motion-capture recordings."""

__all__ = []
