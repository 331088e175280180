"""Running the model: the Taichi engine, the chunked Monte Carlo job, running reductions, executors."""
