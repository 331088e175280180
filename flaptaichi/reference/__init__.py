"""An independent vectorised NumPy model of the mechanism: the test oracle and the benchmark baseline."""
