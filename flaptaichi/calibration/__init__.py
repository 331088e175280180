"""Model calibration: fit chosen config keys so the model matches measured reliabilities or output statistics."""
