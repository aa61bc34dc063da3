# Calibration: not yet built
