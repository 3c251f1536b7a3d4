# objectives: design -> DEM run -> objective values; single-ball trajectory (SUNDIALS CVODE); empirical power.
