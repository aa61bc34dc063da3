# Detection: not yet built
