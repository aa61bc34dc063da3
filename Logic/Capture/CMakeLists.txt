# Capture: not yet built
