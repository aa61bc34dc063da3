# Recognition: not yet built
