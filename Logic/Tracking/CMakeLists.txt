# Tracking: not yet built
