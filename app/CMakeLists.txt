# app: the liftopt command line.
