# Reconstruction: not yet built
