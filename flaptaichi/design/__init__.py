"""Reliability-based tolerance allocation: the cheapest tolerances that meet the reliability requirements."""
