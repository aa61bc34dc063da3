# Sequence: not yet built
