# Evaluation: not yet built
