# Simulation: not yet built
