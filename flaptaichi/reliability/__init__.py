"""Probability estimates: intervals, estimate objects and the estimators behind one seam."""
