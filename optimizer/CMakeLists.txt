# optimizer: design space, Gaussian processes, acquisition, Pareto, archive. Knows nothing of mills.
