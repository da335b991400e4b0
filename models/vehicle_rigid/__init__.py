"""Rigid vehicle on a perfect track: the carrier of the EN 50318 reference case (C core)."""
